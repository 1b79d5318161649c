//! Normalised density-estimation kernels in one, two and three dimensions.
//!
//! `K_n(d; r)` integrates to 1 over `R^n` as a function of the point at distance `d`
//! from the centre, with support `d ≤ r`. The blur dimension of an estimator
//! (Bitterli & Jarosz 2017, *Beyond Points and Beams*: `n = 3 − dim(X) − dim(Y)` for a
//! photon sample `X` and a camera sample `Y`; each estimator's is in the table of the
//! README's "The estimators" section) selects which one it uses.

use core::f64::consts::PI;

/// A radially symmetric kernel shape.
///
/// | shape | `K1(d)` | `K2(d)` | `K3(d)` |
/// |---|---|---|---|
/// | `Box` | `1 / (2r)` | `1 / (π r²)` | `3 / (4π r³)` |
/// | `Epanechnikov` | `3/(4r) (1 - q²)` | `2/(π r²) (1 - q²)` | `15/(8π r³) (1 - q²)` |
///
/// with `q = d / r`, all zero for `d > r`. Box kernels are what the chord estimators
/// (P-B3D, Q-B1D) integrate; Epanechnikov (Silverman 1986, §3.3) is the smooth choice,
/// second order like the box, with lower asymptotic mean integrated squared error.
///
/// # Numerics
///
/// Every evaluation returns `None` unless `r > 0` and `d` are finite; `|d|` is used,
/// so the 1D kernel takes a signed offset. The support is closed: `d = r` is inside.
///
/// ```
/// use photon_kernels::kernel::Kernel;
/// assert_eq!(Kernel::Box.k1(0.3, 0.5), Some(1.0));
/// assert_eq!(Kernel::Epanechnikov.k1(0.5, 0.5), Some(0.0));
/// assert_eq!(Kernel::Box.k3(0.6, 0.5), Some(0.0));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Kernel {
    /// Constant over the ball of radius `r`.
    #[default]
    Box,
    /// `∝ 1 - (d/r)²` over the ball of radius `r`.
    Epanechnikov,
}

impl Kernel {
    /// The 1D kernel `K1(d; r)` of a signed offset `d`.
    #[inline]
    #[must_use]
    pub fn k1(self, d: f64, r: f64) -> Option<f64> {
        self.eval::<1>(d, r)
    }

    /// The 2D kernel `K2(d; r)` of a distance `d`.
    #[inline]
    #[must_use]
    pub fn k2(self, d: f64, r: f64) -> Option<f64> {
        self.eval::<2>(d, r)
    }

    /// The 3D kernel `K3(d; r)` of a distance `d`.
    #[inline]
    #[must_use]
    pub fn k3(self, d: f64, r: f64) -> Option<f64> {
        self.eval::<3>(d, r)
    }

    /// `c_N / r^N` times the profile, with `c_N` the table's constants.
    #[inline]
    fn eval<const N: usize>(self, d: f64, r: f64) -> Option<f64> {
        if !(r > 0.0 && r.is_finite() && d.is_finite()) {
            return None;
        }
        let q = d.abs() / r;
        if q > 1.0 {
            return Some(0.0);
        }
        // Indexed by dimension − 1: box 1/(2r), 1/(πr²), 3/(4πr³); Epanechnikov
        // 3/(4r), 2/(πr²), 15/(8πr³).
        const BOX: [f64; 3] = [0.5, 1.0 / PI, 0.75 / PI];
        const EPANECHNIKOV: [f64; 3] = [0.75, 2.0 / PI, 1.875 / PI];
        let rn = match N {
            1 => r,
            2 => r * r,
            _ => r * r * r,
        };
        let value = match self {
            Kernel::Box => BOX[N - 1] / rn,
            Kernel::Epanechnikov => EPANECHNIKOV[N - 1] * (1.0 - q) * (1.0 + q) / rn,
        };
        value.is_finite().then_some(value)
    }
}

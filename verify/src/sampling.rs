//! Small sampling helpers of the renderer: a per-task random stream, light choice,
//! hemisphere and cone directions.

use glam::DVec3;
use photon_kernels::geometry::orthonormal_basis;
use photon_kernels::random::uniform;
use rand_pcg::Pcg64Mcg;

/// A random stream keyed by `(seed, stream, index)`, so every pixel and every photon
/// path has its own, whatever the thread that runs it.
pub struct Rng(Pcg64Mcg);

impl Rng {
    /// The stream for one task.
    pub fn new(seed: u64, stream: u64, index: u64) -> Self {
        // SplitMix64 finaliser over the key: distinct keys give unrelated states.
        let mut z = seed
            ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03);
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        };
        let state = (u128::from(next()) << 64) | u128::from(next()) | 1;
        Rng(Pcg64Mcg::new(state))
    }

    /// A uniform number in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        uniform(&mut self.0)
    }

    /// Two uniform numbers.
    pub fn pair(&mut self) -> [f64; 2] {
        [self.uniform(), self.uniform()]
    }
}

/// A cosine-weighted direction about the unit `n` (pdf `cos θ / π`).
pub fn cosine_hemisphere(n: DVec3, u: [f64; 2]) -> DVec3 {
    let r = u[0].sqrt();
    let phi = std::f64::consts::TAU * u[1];
    let (t1, t2) = orthonormal_basis(n);
    (t1 * (r * phi.cos()) + t2 * (r * phi.sin()) + n * (1.0 - u[0]).max(0.0).sqrt()).normalize()
}

/// A uniform direction in the cone `w · axis ≥ cos_max` (pdf `1 / (2π (1 − cos_max))`).
pub fn uniform_cone(axis: DVec3, cos_max: f64, u: [f64; 2]) -> DVec3 {
    let cos = 1.0 - u[0] * (1.0 - cos_max);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * u[1];
    let (t1, t2) = orthonormal_basis(axis);
    (t1 * (sin * phi.cos()) + t2 * (sin * phi.sin()) + axis * cos).normalize()
}

/// A uniform point on a triangle `p0 + u e1 + v e2`.
pub fn triangle_point(p0: DVec3, e1: DVec3, e2: DVec3, u: [f64; 2]) -> DVec3 {
    let s = u[0].sqrt();
    let (b1, b2) = (1.0 - s, u[1] * s);
    p0 + e1 * b1 + e2 * b2
}

/// The index `i` with `cdf[i-1] ≤ u · total < cdf[i]`.
pub fn pick(cdf: &[f64], u: f64) -> usize {
    let target = u * cdf.last().copied().unwrap_or(0.0);
    cdf.partition_point(|&c| c <= target)
        .min(cdf.len().saturating_sub(1))
}

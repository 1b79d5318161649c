//! Photon beams: B-B1D (Jarosz et al. 2011, "Beam × Beam (1D)").

use glam::DVec3;

use super::{Contribution, Edge, Medium, at_point};
use crate::geometry::{Segment, closest_approach};
use crate::kernel::Kernel;
use crate::math;
use crate::phase::Phase;

/// A photon beam: the segment `x_b + t w_b`, `t ∈ [0, length]`, that replaces the
/// collision along one photon path segment, with the weight `Φ` before it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhotonBeam {
    origin: DVec3,
    edge: Edge,
    weight: f64,
}

impl PhotonBeam {
    /// A beam, checked. A short beam has `edge.decay = 0`; a long one `σ_t`.
    ///
    /// # Numerics
    ///
    /// `None` unless all is finite, the direction unit to 1e-9, the length and the
    /// weight non-negative.
    #[inline]
    #[must_use]
    pub fn new(origin: DVec3, edge: Edge, weight: f64) -> Option<Self> {
        let ok = origin.is_finite() && edge.is_valid() && weight >= 0.0 && weight.is_finite();
        ok.then_some(Self {
            origin,
            edge,
            weight,
        })
    }

    /// The start `x_b`.
    #[inline]
    #[must_use]
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The edge: direction, length, decay.
    #[inline]
    #[must_use]
    pub fn edge(&self) -> Edge {
        self.edge
    }

    /// The weight `Φ`.
    #[inline]
    #[must_use]
    pub fn weight(&self) -> f64 {
        self.weight
    }
}

/// B-B1D: `K1(d) σ_s f_p(w_b · −w_c) Tr(s*) e^{−k t*} Φ / |w_b × w_c|`, with `d`, `s*`,
/// `t*` the distance and parameters of closest approach of the two lines, `k` the
/// beam's decay (`Tr(t*)` for a long beam).
///
/// Jarosz et al. 2011, the "Beam × Beam (1D)" estimate, with the 1D kernel blurring
/// along `w_b × w_c`.
///
/// # Numerics
///
/// `None` when the closest points fall outside the segment or the beam, when the beam
/// and the segment are parallel to within 1e-12 rad (the Jacobian vanishes: see
/// [`closest_approach`]), or `r` is not positive. Value 0 outside the kernel.
#[inline]
pub fn bb1d<P: Phase>(
    medium: &Medium<P>,
    beam: &PhotonBeam,
    seg: &Segment,
    kernel: Kernel,
    r: f64,
) -> Option<Contribution> {
    let a = closest_approach(seg, beam.origin, beam.edge.dir)?;
    if !(a.s >= seg.s_min() && a.s <= seg.s_max() && a.t >= 0.0 && a.t <= beam.edge.length) {
        return None;
    }
    let k = kernel.k1(a.distance, r)?;
    // Camera transmittance and the beam's own throughput in one exponential.
    let throughput = math::exp(-(medium.sigma_t() * a.s + beam.edge.decay * a.t));
    let phase = medium.camera_phase(beam.edge.dir, seg.dir())?;
    let value = k * medium.sigma_s() * phase * throughput * beam.weight / a.sin_theta;
    Contribution::finite(value, at_point(a.s), a.sin_theta, 0)
}

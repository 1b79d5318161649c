//! Light transport shared by photon tracing and the path tracer: medium state along
//! rays, surface hits, emission sampling and next-event connections.

use std::f64::consts::PI;

use glam::DVec3;
use photon_kernels::transmittance::transmittance;

use crate::sampling::{Rng, cosine_hemisphere, pick, triangle_point, uniform_cone};
use crate::scene::{Light, Scene};

/// What a ray in the scene meets first.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    /// Distance along the ray.
    pub t: f64,
    /// The triangle.
    pub triangle: u32,
}

impl Scene {
    /// Whether triangle `i` is a medium boundary (rays pass through it).
    pub fn is_boundary(&self, i: u32) -> bool {
        self.materials[self.triangles[i as usize].material as usize].boundary
    }

    /// The first triangle (surface or boundary) along the ray within `t_max`.
    pub fn first_hit(
        &self,
        origin: DVec3,
        dir: DVec3,
        t_max: f64,
        skip: Option<u32>,
    ) -> Option<SurfaceHit> {
        self.bvh
            .closest(&self.triangles, origin, dir, t_max, skip)
            .map(|h| SurfaceHit {
                t: h.t,
                triangle: h.triangle,
            })
    }

    /// Whether a surface (not a medium boundary) blocks `(0, dist)` along `dir`; the
    /// triangles in `ends` (those the segment starts or ends on) never block it.
    pub fn occluded(&self, origin: DVec3, dir: DVec3, dist: f64, ends: [Option<u32>; 2]) -> bool {
        self.bvh.occluded(&self.triangles, origin, dir, dist, |i| {
            ends.contains(&Some(i)) || self.is_boundary(i)
        })
    }

    /// Whether a surface or a medium boundary blocks `(0, dist)` along `dir`: the
    /// visibility of a photon plane's or volume's point, which must be reached inside
    /// the medium.
    pub fn occluded_or_leaves(&self, origin: DVec3, dir: DVec3, dist: f64) -> bool {
        let bounded = self.medium.is_some_and(|m| m.bounded);
        self.bvh.occluded(&self.triangles, origin, dir, dist, |i| {
            !bounded && self.is_boundary(i)
        })
    }

    /// The medium intervals `[s0, s1]` along a ray up to `t_max` that starts in the
    /// medium or not (`inside`), stopping at the first surface; returns them with that
    /// surface (if any).
    pub fn medium_intervals(
        &self,
        origin: DVec3,
        dir: DVec3,
        t_max: f64,
        mut inside: bool,
        skip: Option<u32>,
        out: &mut Vec<(f64, f64)>,
    ) -> Option<SurfaceHit> {
        out.clear();
        let Some(medium) = self.medium else {
            return self.first_hit(origin, dir, t_max, skip);
        };
        if !medium.bounded {
            let hit = self.first_hit(origin, dir, t_max, skip);
            out.push((0.0, hit.map_or(t_max, |h| h.t)));
            return hit;
        }
        let mut start = 0.0;
        let mut skip = skip;
        loop {
            let hit = self.first_hit(origin + dir * start, dir, t_max - start, skip);
            let end = hit.map_or(t_max, |h| start + h.t);
            if inside && end > start {
                out.push((start, end));
            }
            match hit {
                Some(h) if self.is_boundary(h.triangle) => {
                    inside = !inside;
                    start = end;
                    skip = Some(h.triangle);
                }
                Some(h) => {
                    return Some(SurfaceHit {
                        t: end,
                        triangle: h.triangle,
                    });
                }
                None => return None,
            }
        }
    }

    /// Transmittance `exp(−σ_t · medium length)` along `(0, dist)` of `dir` from `origin`,
    /// 0 if a surface blocks it; the triangles in `ends` (the segment's endpoints) do not.
    /// `σ_t` is the extinction of the colour channel the path carries.
    pub fn shadow_transmittance(
        &self,
        sigma_t: f64,
        origin: DVec3,
        dir: DVec3,
        dist: f64,
        inside: bool,
        ends: [Option<u32>; 2],
    ) -> f64 {
        let Some(medium) = self.medium else {
            return if self.occluded(origin, dir, dist, ends) {
                0.0
            } else {
                1.0
            };
        };
        if !medium.bounded {
            return if self.occluded(origin, dir, dist, ends) {
                0.0
            } else {
                transmittance(sigma_t, dist).expect("a validated medium over a finite distance")
            };
        }
        let mut intervals = Vec::new();
        // Stop short of the end triangle so that it does not count as a blocking surface.
        let end = if ends[1].is_some() {
            dist * (1.0 - 1e-9)
        } else {
            dist
        };
        if self
            .medium_intervals(origin, dir, end, inside, ends[0], &mut intervals)
            .is_some()
        {
            return 0.0;
        }
        let length: f64 = intervals.iter().map(|(a, b)| b - a).sum();
        transmittance(sigma_t, length).expect("a validated medium over finite intervals")
    }
}

/// An emitted photon.
pub struct Emission {
    /// Where it leaves the light.
    pub origin: DVec3,
    /// The unit direction.
    pub dir: DVec3,
    /// Power over pdf, per channel (for one photon path; divide by the path count).
    pub power: DVec3,
    /// The emitting triangle, for area lights (skipped by the first ray).
    pub triangle: Option<u32>,
}

/// Samples a photon from the lights, chosen by power.
pub fn sample_emission(scene: &Scene, rng: &mut Rng) -> Emission {
    let i = pick(&scene.light_cdf, rng.uniform());
    let light = &scene.lights[i];
    let p_light = {
        let lo = if i == 0 { 0.0 } else { scene.light_cdf[i - 1] };
        (scene.light_cdf[i] - lo) / scene.total_power()
    };
    let power = scene.light_power(light) / p_light;
    match *light {
        Light::Point { position, .. } => {
            let [u0, u1] = rng.pair();
            let cos = 1.0 - 2.0 * u0;
            let sin = (1.0 - cos * cos).max(0.0).sqrt();
            let phi = 2.0 * PI * u1;
            Emission {
                origin: position,
                dir: DVec3::new(sin * phi.cos(), sin * phi.sin(), cos),
                power,
                triangle: None,
            }
        }
        Light::Spot {
            position,
            axis,
            cos_cone,
            ..
        } => Emission {
            origin: position,
            dir: uniform_cone(axis, cos_cone, rng.pair()),
            power,
            triangle: None,
        },
        Light::Area { triangle } => {
            let t = &scene.triangles[triangle as usize];
            let origin = triangle_point(t.p0, t.e1, t.e2, rng.pair());
            Emission {
                origin,
                dir: cosine_hemisphere(t.normal, rng.pair()),
                power,
                triangle: Some(triangle),
            }
        }
    }
}

/// A next-event connection from a point to a light sample.
pub struct LightSample {
    /// Unit direction towards the light.
    pub dir: DVec3,
    /// Distance to it.
    pub dist: f64,
    /// Incident radiance times the geometry term over the pdf (before transmittance and
    /// the scattering function at the receiving point).
    pub weight: DVec3,
    /// The emitting triangle, skipped by the shadow ray.
    pub triangle: Option<u32>,
    /// The density of `dir` per steradian for an area light (`None` for point and spot
    /// lights, which no other strategy can sample), for multiple importance sampling.
    pub pdf: Option<f64>,
}

/// The density per steradian with which [`sample_light`] at `p` picks the direction to
/// the point `q` of the emissive triangle `triangle`: its light's share of the power
/// over its area, times `|q − p|² / cos θ_light` (0 on the back side).
pub fn area_light_pdf(scene: &Scene, p: DVec3, triangle: u32, q: DVec3) -> f64 {
    let t = &scene.triangles[triangle as usize];
    let to_p = p - q;
    let d2 = to_p.length_squared();
    let cos = t.normal.dot(to_p) / d2.sqrt();
    if !(cos > 0.0) {
        return 0.0;
    }
    // Picked in proportion to its sampling power (as `light_cdf`), then uniformly by area.
    let share = scene.sampling_power(&Light::Area { triangle }) / scene.total_power();
    share / t.area * d2 / cos
}

/// Samples a light for next-event estimation at `p`: a light by power, then a point on
/// it (area lights uniformly by area).
pub fn sample_light(scene: &Scene, p: DVec3, rng: &mut Rng) -> Option<LightSample> {
    let i = pick(&scene.light_cdf, rng.uniform());
    let lo = if i == 0 { 0.0 } else { scene.light_cdf[i - 1] };
    let p_light = (scene.light_cdf[i] - lo) / scene.total_power();
    let uv = rng.pair();
    // The light's point, its intensity towards `p`, its triangle and (area, cos θ_light).
    let (target, intensity, triangle, area_cos) = match scene.lights[i] {
        Light::Point {
            position,
            intensity,
        } => (position, intensity, None, None),
        Light::Spot {
            position,
            axis,
            cos_cone,
            intensity,
        } => {
            let d = (p - position).normalize();
            if d.dot(axis) < cos_cone {
                return None;
            }
            (position, intensity, None, None)
        }
        Light::Area { triangle } => {
            let t = &scene.triangles[triangle as usize];
            let q = triangle_point(t.p0, t.e1, t.e2, uv);
            let to_p = p - q;
            let d2 = to_p.length_squared();
            let cos = t.normal.dot(to_p) / d2.sqrt();
            if cos <= 0.0 {
                return None;
            }
            let emission = scene.materials[t.material as usize].emission;
            // Radiance × cos_light × area: the intensity of the sampled patch.
            (
                q,
                emission * (cos * t.area),
                Some(triangle),
                Some((t.area, cos)),
            )
        }
    };
    let v = target - p;
    let d2 = v.length_squared();
    let dist = d2.sqrt();
    if !(dist > 0.0) {
        return None;
    }
    Some(LightSample {
        dir: v / dist,
        dist,
        weight: intensity / (d2 * p_light),
        triangle,
        pdf: area_cos.map(|(area, cos)| p_light / area * d2 / cos),
    })
}

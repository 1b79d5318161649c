//! Closest-hit and any-hit queries over the scene's triangles: an `obvhs` compressed
//! wide BVH in f32 for culling, with boxes widened outward so that f32 rounding never
//! culls a true hit, and the exact ray–triangle test in f64.

use glam::{DVec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::ploc::PlocBuilder;
use obvhs::ray::{Ray, RayHit};
use obvhs::{Boundable, BvhBuildParams};

use super::Triangle;

/// A ray–surface hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray direction.
    pub t: f64,
    /// The triangle's index.
    pub triangle: u32,
}

/// An f32 box around f64 geometry, rounded outward.
#[derive(Clone, Copy)]
pub(crate) struct WideBox(pub Aabb);

impl Boundable for WideBox {
    fn aabb(&self) -> Aabb {
        self.0
    }
}

impl WideBox {
    /// The f32 box containing `[lo, hi]` widened by `margin` on every side.
    pub(crate) fn new(lo: DVec3, hi: DVec3, margin: f64) -> Self {
        let down = |x: f64| ((x - margin) as f32).next_down();
        let up = |x: f64| ((x + margin) as f32).next_up();
        Self(Aabb::new(
            Vec3A::new(down(lo.x), down(lo.y), down(lo.z)),
            Vec3A::new(up(hi.x), up(hi.y), up(hi.z)),
        ))
    }
}

/// How far back along the ray the f32 culling ray starts. `obvhs` 0.4's wide-BVH node
/// test ignores the ray's `tmin` and culls every box the ray leaves before `t = 1e-4`
/// (`cwbvh::node::EPSILON`): a wall 5e-5 ahead of a shadow ray's origin was not
/// tested. Starting the culling ray twice that far back puts every box the real ray
/// meets beyond it.
pub(crate) const CULLING_SHIFT: f64 = 2e-4;

/// The smallest margin of the boxes: far above the f32 rounding of a culling ray's
/// origin `CULLING_SHIFT` back from a point near the scene's origin.
pub(crate) const MIN_MARGIN: f64 = 1e-6 * CULLING_SHIFT;

/// An f32 ray for culling the unit ray `origin + t dir`, `t ∈ [0, t_max]`: it starts
/// [`CULLING_SHIFT`] earlier, and its parameter range is widened like the boxes.
pub(crate) fn culling_ray(origin: DVec3, dir: DVec3, t_max: f64) -> Ray {
    Ray::new(
        (origin - dir * CULLING_SHIFT).as_vec3a(),
        dir.as_vec3a(),
        0.0,
        culling_t(t_max),
    )
}

/// The parameter of the culling ray, rounded up, that covers the point at distance `t`
/// along the real ray.
fn culling_t(t: f64) -> f32 {
    if t.is_finite() {
        ((t + CULLING_SHIFT) as f32 * (1.0 + 1e-5)).next_up()
    } else {
        f32::INFINITY
    }
}

/// Builds a binary BVH (for box queries) and the wide BVH made from it (for rays) over
/// widened boxes.
pub(crate) fn build_bvhs(boxes: &[WideBox], params: BvhBuildParams) -> (Bvh2, CwBvh) {
    let indices = (0..boxes.len() as u32).collect();
    let mut bvh2 = PlocBuilder::with_capacity(boxes.len()).build(
        params.ploc_search_distance,
        boxes,
        indices,
        params.sort_precision,
        params.search_depth_threshold,
    );
    ReinsertionOptimizer::default().run(&mut bvh2, params.reinsertion_batch_ratio, None);
    let cwbvh = bvh2_to_cwbvh(&bvh2, params.max_prims_per_leaf.clamp(1, 3), true, false);
    (bvh2, cwbvh)
}

/// The accelerator. Empty scenes (an infinite medium) have no BVH and no hits.
pub struct TriangleBvh {
    bvh: Option<(Bvh2, CwBvh)>,
    boxes: Vec<WideBox>,
}

/// Exact ray–triangle intersection in f64 (Möller & Trumbore 1997): the distance in
/// `(t_min, t_max)`, edges inclusive.
#[inline]
pub fn intersect(tri: &Triangle, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> Option<f64> {
    let p = dir.cross(tri.e2);
    let det = tri.e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - tri.p0;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(tri.e1);
    let v = dir.dot(q) * inv;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    let t = tri.e2.dot(q) * inv;
    (t > t_min && t < t_max).then_some(t)
}

/// A shadow ray's open segment `(0, dist)` along the unit `dir` from `origin`, with its
/// end and the size of its coordinates computed once for a list of triangles.
#[derive(Clone, Copy, Debug)]
pub struct ShadowSegment {
    origin: DVec3,
    dir: DVec3,
    dist: f64,
    end: DVec3,
    /// The largest absolute coordinate of its ends.
    scale: f64,
}

impl ShadowSegment {
    /// The segment.
    #[inline]
    pub fn new(origin: DVec3, dir: DVec3, dist: f64) -> Self {
        let end = origin + dir * dist;
        Self {
            origin,
            dir,
            dist,
            end,
            scale: origin.abs().max(end.abs()).max_element(),
        }
    }

    /// Whether the triangle blocks the segment: [`intersect`], after a cheaper test
    /// that gives the same answer: a segment whose ends lie on one side of the
    /// triangle's plane, both farther from it than 1e-9 of the coordinates (far above
    /// the rounding of either test), cannot cross it.
    #[inline]
    pub fn blocked_by(&self, tri: &Triangle) -> bool {
        let (h0, h1) = (
            tri.normal.dot(self.origin - tri.p0),
            tri.normal.dot(self.end - tri.p0),
        );
        let m = 1e-9 * self.scale.max(tri.p0.abs().max_element());
        if (h0 > m && h1 > m) || (h0 < -m && h1 < -m) {
            return false;
        }
        intersect(tri, self.origin, self.dir, 0.0, self.dist).is_some()
    }
}

impl TriangleBvh {
    /// Builds the BVH; boxes are widened by `1e-6` of the scene's extent (at least
    /// `MIN_MARGIN`) plus f32 rounding, far more than the f32 culling ray's own error
    /// inside the scene.
    pub fn build(tris: &[Triangle]) -> Self {
        if tris.is_empty() {
            return Self {
                bvh: None,
                boxes: Vec::new(),
            };
        }
        let extent = tris
            .iter()
            .flat_map(|t| [t.p0, t.p0 + t.e1, t.p0 + t.e2])
            .fold(0.0f64, |m, p| m.max(p.abs().max_element()));
        let margin = (1e-6 * extent).max(MIN_MARGIN);
        let boxes: Vec<WideBox> = tris
            .iter()
            .map(|t| {
                let (a, b, c) = (t.p0, t.p0 + t.e1, t.p0 + t.e2);
                WideBox::new(a.min(b).min(c), a.max(b).max(c), margin)
            })
            .collect();
        let bvh = build_bvhs(&boxes, BvhBuildParams::medium_build());
        Self {
            bvh: Some(bvh),
            boxes,
        }
    }

    /// The closest hit in `(0, t_max)` along the unit `dir`, skipping triangle `skip`
    /// (the one the ray leaves).
    pub fn closest(
        &self,
        tris: &[Triangle],
        origin: DVec3,
        dir: DVec3,
        t_max: f64,
        skip: Option<u32>,
    ) -> Option<Hit> {
        let (_, bvh) = self.bvh.as_ref()?;
        let mut best: Option<Hit> = None;
        let mut ray_hit = RayHit::none();
        bvh.ray_traverse(culling_ray(origin, dir, t_max), &mut ray_hit, |_, id| {
            let index = bvh.primitive_indices[id];
            if Some(index) == skip {
                return f32::INFINITY;
            }
            let limit = best.map_or(t_max, |b| b.t);
            match intersect(&tris[index as usize], origin, dir, 0.0, limit) {
                Some(t) => {
                    best = Some(Hit { t, triangle: index });
                    // Rounded up, so that the f32 traversal never culls a nearer exact hit.
                    culling_t(t)
                }
                None => f32::INFINITY,
            }
        });
        best
    }

    /// Whether anything blocks the open segment `(0, dist)` along the unit `dir`,
    /// ignoring triangles for which `passes(index)` is true (medium boundaries, and the
    /// triangles the segment starts and ends on: a shadow ray must not be blocked by its
    /// own endpoints).
    pub fn occluded(
        &self,
        tris: &[Triangle],
        origin: DVec3,
        dir: DVec3,
        dist: f64,
        passes: impl Fn(u32) -> bool,
    ) -> bool {
        let Some((_, bvh)) = self.bvh.as_ref() else {
            return false;
        };
        !bvh.ray_traverse_miss(culling_ray(origin, dir, dist), |_, id| {
            let index = bvh.primitive_indices[id];
            if passes(index) {
                return f32::INFINITY;
            }
            match intersect(&tris[index as usize], origin, dir, 0.0, dist) {
                Some(_) => 0.0,
                None => f32::INFINITY,
            }
        })
    }

    /// Calls `f` for every triangle the ray crosses in `(0, t_max)`.
    pub fn for_each_hit(
        &self,
        tris: &[Triangle],
        origin: DVec3,
        dir: DVec3,
        t_max: f64,
        mut f: impl FnMut(u32),
    ) {
        let Some((_, bvh)) = self.bvh.as_ref() else {
            return;
        };
        bvh.ray_traverse_anyhit(culling_ray(origin, dir, t_max), |_, id| {
            let index = bvh.primitive_indices[id];
            if intersect(&tris[index as usize], origin, dir, 0.0, t_max).is_some() {
                f(index);
            }
        });
    }

    /// Whether some triangle whose box overlaps the box `[lo, hi]` satisfies `pred`.
    pub fn any_touching(&self, lo: DVec3, hi: DVec3, mut pred: impl FnMut(u32) -> bool) -> bool {
        let mut found = false;
        self.for_each_touching(lo, hi, |i| {
            found = pred(i);
            !found // stop at the first
        });
        found
    }

    /// Calls `f` for every triangle whose (widened) box overlaps the box `[lo, hi]`, each
    /// once, until `f` returns false.
    pub fn for_each_touching(&self, lo: DVec3, hi: DVec3, mut f: impl FnMut(u32) -> bool) {
        let Some((bvh2, _)) = self.bvh.as_ref() else {
            return;
        };
        let query = WideBox::new(lo, hi, 0.0).0;
        let mut more = true;
        bvh2.aabb_traverse(query, |bvh, node| {
            let node = &bvh.nodes[node as usize];
            let first = node.first_index as usize;
            for &i in &bvh.primitive_indices[first..first + node.prim_count as usize] {
                if self.boxes[i as usize].0.intersect_aabb(&query) && !f(i) {
                    more = false;
                    break;
                }
            }
            more
        });
    }

    /// Whether any triangle's box overlaps the box `[lo, hi]`: a photon primitive whose
    /// bounds touch no geometry needs no visibility test.
    pub fn touches(&self, lo: DVec3, hi: DVec3) -> bool {
        let Some((bvh2, _)) = self.bvh.as_ref() else {
            return false;
        };
        let query = WideBox::new(lo, hi, 0.0).0;
        let mut touched = false;
        bvh2.aabb_traverse(query, |bvh, node| {
            let node = &bvh.nodes[node as usize];
            let first = node.first_index as usize;
            touched = bvh.primitive_indices[first..first + node.prim_count as usize]
                .iter()
                .any(|&i| self.boxes[i as usize].0.intersect_aabb(&query));
            !touched // stop at the first touch
        });
        touched
    }
}

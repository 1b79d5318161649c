//! Photon primitives in `obvhs` BVHs, and the queries of camera segments and camera
//! points against them.

use glam::{DVec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::bvh2::Bvh2;
use obvhs::cwbvh::CwBvh;

use crate::photon::Stored;
use crate::scene::bvh::{WideBox, build_bvhs, culling_ray};

/// Primitives of one kind with a BVH over their (widened) bounds.
pub struct PrimitiveIndex<T> {
    /// The primitives.
    pub items: Vec<Stored<T>>,
    bvh: Option<(Bvh2, CwBvh)>,
}

impl<T: Copy + Send + Sync> PrimitiveIndex<T> {
    /// Builds the index; `bounds(prim)` gives each primitive's support as a box.
    pub fn build(items: Vec<Stored<T>>, bounds: impl Fn(&T) -> (DVec3, DVec3)) -> Self {
        if items.is_empty() {
            return Self { items, bvh: None };
        }
        let raw: Vec<(DVec3, DVec3)> = items.iter().map(|s| bounds(&s.prim)).collect();
        let extent = raw.iter().fold(0.0f64, |m, (lo, hi)| {
            m.max(lo.abs().max_element()).max(hi.abs().max_element())
        });
        let margin = 1e-6 * extent.max(1e-30);
        let boxes: Vec<WideBox> = raw
            .iter()
            .map(|&(lo, hi)| WideBox::new(lo, hi, margin))
            .collect();
        let bvh = build_bvhs(&boxes, BvhBuildParams::fast_build());
        Self {
            items,
            bvh: Some(bvh),
        }
    }

    /// Calls `f` for every primitive whose box the ray `origin + s dir`, `s ∈ [0,
    /// s_max]`, may cross (a superset: the kernel decides).
    pub fn for_each_on_ray(
        &self,
        origin: DVec3,
        dir: DVec3,
        s_max: f64,
        mut f: impl FnMut(&Stored<T>),
    ) {
        let Some((_, bvh)) = &self.bvh else { return };
        bvh.ray_traverse_anyhit(culling_ray(origin, dir, s_max), |_, id| {
            f(&self.items[bvh.primitive_indices[id] as usize]);
        });
    }

    /// Calls `f` for every primitive whose box may contain `p` (a superset).
    pub fn for_each_at_point(&self, p: DVec3, mut f: impl FnMut(&Stored<T>)) {
        let Some((bvh2, _)) = &self.bvh else { return };
        let q = Vec3A::new(p.x as f32, p.y as f32, p.z as f32);
        bvh2.point_traverse(q, |bvh, node| {
            let node = &bvh.nodes[node as usize];
            let first = node.first_index as usize;
            for &i in &bvh.primitive_indices[first..first + node.prim_count as usize] {
                f(&self.items[i as usize]);
            }
            true
        });
    }

    /// How many primitives.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

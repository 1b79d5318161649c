//! Photon primitives in `obvhs` BVHs, and the queries of camera segments and camera
//! points against them.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{DMat3, DVec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::bvh2::Bvh2;
use obvhs::cwbvh::CwBvh;
use rayon::prelude::*;

use crate::scene::Camera;
use crate::scene::bvh::{MIN_MARGIN, WideBox, build_bvhs, culling_ray};

/// Primitives of one kind (`Stored` primitives, or kernel planes) with a BVH over their
/// (widened) bounds. Queries pass each candidate's index with it.
pub struct PrimitiveIndex<T> {
    /// The primitives.
    pub items: Vec<T>,
    /// Their widened bounds.
    boxes: Vec<WideBox>,
    /// The BVH over `boxes`, built by the first query that needs it: a tiled render's
    /// camera rays read the grid alone, and with planes or beams need no BVH at all.
    bvh: OnceLock<Option<(Bvh2, CwBvh)>>,
    /// Camera-ray candidates by image tile, built before rendering; `None` if they
    /// would exceed [`MAX_GRID_ENTRIES`] (the camera rays then query the BVH).
    grid: OnceLock<Option<TileGrid>>,
}

impl<T: Copy + Send + Sync> PrimitiveIndex<T> {
    /// Builds the index; `bounds(prim)` gives each primitive's support as a box.
    pub fn build(items: Vec<T>, bounds: impl Fn(&T) -> (DVec3, DVec3)) -> Self {
        let raw: Vec<(DVec3, DVec3)> = items.iter().map(&bounds).collect();
        let extent = raw.iter().fold(0.0f64, |m, (lo, hi)| {
            m.max(lo.abs().max_element()).max(hi.abs().max_element())
        });
        let margin = (1e-6 * extent).max(MIN_MARGIN);
        let boxes: Vec<WideBox> = raw
            .iter()
            .map(|&(lo, hi)| WideBox::new(lo, hi, margin))
            .collect();
        Self {
            items,
            boxes,
            bvh: OnceLock::new(),
            grid: OnceLock::new(),
        }
    }

    /// The BVH, built on first use; `None` without primitives.
    fn bvh(&self) -> Option<&(Bvh2, CwBvh)> {
        self.bvh
            .get_or_init(|| {
                (!self.boxes.is_empty())
                    .then(|| build_bvhs(&self.boxes, BvhBuildParams::fast_build()))
            })
            .as_ref()
    }

    /// Builds the camera-ray candidates by image tile (once): `hull(prim)` gives points
    /// whose convex hull contains the primitive's support, and a lower bound on the
    /// support's distance from the camera (0 if unknown).
    ///
    /// Returns whether the grid is there: `false` where it would hold more than
    /// [`MAX_GRID_ENTRIES`] primitive–tile entries.
    pub fn prepare_camera_grid(
        &self,
        proj: &Projection,
        hull: impl Fn(&T) -> (Vec<DVec3>, f64) + Sync,
    ) -> bool {
        self.grid
            .get_or_init(|| TileGrid::build(proj, &self.items, &hull, MAX_GRID_ENTRIES))
            .is_some()
    }

    /// Calls `f(i, prim, k)` for every primitive `i` that segment `k` of `segs` may meet
    /// (a superset: the kernel decides). With `tile = Some((t, pixels))` and the grid of
    /// [`prepare_camera_grid`](Self::prepare_camera_grid), `segs` are segments of camera
    /// rays through image tile `t`, `pixels[b]` the range of those through the tile's
    /// pixel of bit `b` (see [`pixel_bit`]); the candidates are the tile's, primitive
    /// by primitive in ascending index order, each against the segments of the pixels
    /// its footprint meets, so a primitive is read from memory once per batch.
    /// Otherwise segment by segment, the primitives whose box the segment may cross, as
    /// [`for_each_on_ray`](Self::for_each_on_ray).
    pub fn for_each_candidate_batch(
        &self,
        tile: Option<(u32, &[(u32, u32); TILE_PIXELS])>,
        segs: &[photon_kernels::geometry::Segment],
        mut f: impl FnMut(u32, &T, usize),
    ) {
        self.for_each_candidate_prepared(tile, segs, |_, _| (), |i, prim, _, k| f(i, prim, k));
    }

    /// [`for_each_candidate_batch`](Self::for_each_candidate_batch) with
    /// `prepare(i, prim)` formed once per primitive of a tile (what all its segments
    /// share, such as the primitive's coordinates of the camera) and passed to
    /// `f(i, prim, &prepared, k)`; without a tile, once per candidate.
    pub fn for_each_candidate_prepared<'s, C>(
        &'s self,
        tile: Option<(u32, &[(u32, u32); TILE_PIXELS])>,
        segs: &[photon_kernels::geometry::Segment],
        mut prepare: impl FnMut(u32, &'s T) -> C,
        mut f: impl FnMut(u32, &'s T, &C, usize),
    ) {
        match (tile, self.grid.get()) {
            (Some((t, pixels)), Some(Some(grid))) => {
                let (ids, masks) = grid.tile(t);
                for (&i, &mask) in ids.iter().zip(masks) {
                    let prim = &self.items[i as usize];
                    let shared = prepare(i, prim);
                    let mut m = mask;
                    while m != 0 {
                        let (first, end) = pixels[m.trailing_zeros() as usize];
                        m &= m - 1;
                        for k in first..end {
                            f(i, prim, &shared, k as usize);
                        }
                    }
                }
            }
            _ => {
                for (k, seg) in segs.iter().enumerate() {
                    self.for_each_on_ray(seg.origin(), seg.dir(), seg.s_max(), |i, prim| {
                        f(i, prim, &prepare(i, prim), k);
                    });
                }
            }
        }
    }

    /// Calls `f` for every primitive whose box the ray `origin + s dir`, `s ∈ [0,
    /// s_max]`, may cross (a superset: the kernel decides).
    pub fn for_each_on_ray<'s>(
        &'s self,
        origin: DVec3,
        dir: DVec3,
        s_max: f64,
        mut f: impl FnMut(u32, &'s T),
    ) {
        let Some((_, bvh)) = self.bvh() else { return };
        bvh.ray_traverse_anyhit(culling_ray(origin, dir, s_max), |_, id| {
            let i = bvh.primitive_indices[id];
            f(i, &self.items[i as usize]);
        });
    }

    /// Calls `f` for every primitive whose box may contain `p` (a superset).
    pub fn for_each_at_point(&self, p: DVec3, mut f: impl FnMut(u32, &T)) {
        let Some((bvh2, _)) = self.bvh() else { return };
        let q = Vec3A::new(p.x as f32, p.y as f32, p.z as f32);
        bvh2.point_traverse(q, |bvh, node| {
            let node = &bvh.nodes[node as usize];
            let first = node.first_index as usize;
            for &i in &bvh.primitive_indices[first..first + node.prim_count as usize] {
                f(i, &self.items[i as usize]);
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

/// Tiles of the image, `TILE × TILE` pixels each, for camera-ray queries: a tile lists
/// the primitives whose footprint meets it, each with the mask of its pixels that the
/// footprint meets, one bit per pixel.
pub const TILE: u32 = 8;

/// The most primitive–tile entries a camera grid may hold: 28 bytes each while it is
/// built (about 4 GiB here), beside the primitives' own budget
/// ([`DEFAULT_MAX_PRIMITIVES`](crate::render::DEFAULT_MAX_PRIMITIVES)). A plane of the
/// default scene at 256² meets about 54 tiles; at higher resolutions or with many
/// large primitives a pass can need more, and its camera rays then query the BVH.
pub const MAX_GRID_ENTRIES: usize = 150_000_000;

/// Pixels per tile, the bits of a tile mask.
pub const TILE_PIXELS: usize = (TILE * TILE) as usize;

/// The bit of pixel `(x, y)` in its tile's masks, row-major within the tile.
pub fn pixel_bit(x: usize, y: usize) -> usize {
    let t = TILE as usize;
    (y % t) * t + x % t
}

/// The central projection of a pinhole camera onto its image, in pixel coordinates.
#[derive(Clone, Copy, Debug)]
pub struct Projection {
    position: DVec3,
    /// Inverse of the columns `[forward, right, up]`: `d ↦ (λ, λu, λv)`.
    inv: DMat3,
    width: f64,
    height: f64,
    /// The largest `|forward + u right + v up|` over the image (at a corner).
    max_norm: f64,
}

impl Projection {
    /// The projection of `camera`; `None` if its frame is singular.
    pub fn new(camera: &Camera) -> Option<Self> {
        let m = DMat3::from_cols(camera.forward, camera.right, camera.up);
        let det = m.determinant();
        (det.is_finite() && det.abs() > 1e-12).then(|| Self {
            position: camera.position,
            inv: m.inverse(),
            max_norm: [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
                .iter()
                .map(|&(u, v)| (camera.forward + camera.right * u + camera.up * v).length())
                .fold(0.0, f64::max)
                * (1.0 + 1e-12),
            width: f64::from(camera.width),
            height: f64::from(camera.height),
        })
    }

    /// The image point `(x, y)` in pixels of camera coordinates `(λ, λu, λv)` with `λ >
    /// 0` (the inverse of [`Camera::direction`]).
    fn pixel_of(&self, q: DVec3) -> (f64, f64) {
        let (u, v) = (q.y / q.x, q.z / q.x);
        ((u + 1.0) * 0.5 * self.width, (1.0 - v) * 0.5 * self.height)
    }

    /// The camera position.
    pub fn position(&self) -> DVec3 {
        self.position
    }
}

/// Camera-ray candidates by image tile: for each tile, the primitives whose support
/// can meet a ray from the camera through the tile (compressed rows, indices
/// ascending).
struct TileGrid {
    offsets: Vec<u32>,
    entries: Vec<u32>,
    /// For each entry, the pixels of its tile that the primitive's footprint meets.
    masks: Vec<u64>,
}

/// Where a convex support seen from the camera can appear on the image.
enum Footprint {
    /// Nowhere: the support lies behind the camera.
    None,
    /// Possibly anywhere: the support reaches the camera's plane.
    All,
    /// Inside this convex polygon (pixel coordinates, counter-clockwise).
    Polygon(Vec<(f64, f64)>),
}

/// The footprint of the convex hull of `points`, none of which is nearer the camera
/// than `near` (a lower bound on the distance from the camera to the support, 0 if
/// unknown).
///
/// A camera ray's point at distance `s` has depth `λ ≥ s / max|f + u R + v U|` over the
/// image, so no point of the support seen by a ray has depth below `δ = near / max|…|`:
/// the hull is clipped to the half-space `λ ≥ δ` (its vertices there, and where the
/// segments between every two points cross `λ = δ`). The central projection maps a
/// hull of points of positive depth onto the hull of their images, so the polygon
/// contains the image of every point of the support that a camera ray can meet.
fn footprint(proj: &Projection, points: &[DVec3], near: f64) -> Footprint {
    let local: Vec<DVec3> = points
        .iter()
        .map(|&p| proj.inv * (p - proj.position))
        .collect();
    let scale = points.iter().fold(0.0f64, |m, p| {
        m.max((*p - proj.position).abs().max_element())
    });
    let eps = 1e-9 * scale.max(1e-300);
    let delta = near * (1.0 - 1e-9) / proj.max_norm;
    if !(delta > eps) {
        // No usable bound: the support may reach the camera.
        if local.iter().all(|q| q.x < -eps) {
            return Footprint::None;
        }
        if local.iter().any(|q| q.x <= eps) {
            return Footprint::All;
        }
    }
    let delta = delta.max(eps);
    let mut clipped: Vec<DVec3> = local.iter().copied().filter(|q| q.x >= delta).collect();
    if clipped.is_empty() {
        return Footprint::None;
    }
    for (i, a) in local.iter().enumerate() {
        for b in &local[i + 1..] {
            if (a.x - delta) * (b.x - delta) < 0.0 {
                let t = (a.x - delta) / (a.x - b.x);
                let mut q = *a + (*b - *a) * t;
                q.x = q.x.max(delta);
                clipped.push(q);
            }
        }
    }
    let image: Vec<(f64, f64)> = clipped.iter().map(|q| proj.pixel_of(*q)).collect();
    if image
        .iter()
        .any(|&(x, y)| !(x.is_finite() && y.is_finite()))
    {
        return Footprint::All;
    }
    Footprint::Polygon(convex_hull(image))
}

/// Andrew's monotone chain: the convex hull, counter-clockwise, without collinear points.
pub(crate) fn convex_hull(mut p: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// Margin in pixels around footprints: far above the rounding of projections and of
/// camera directions (about 1e-12 pixels), far below a pixel.
const PIXEL_MARGIN: f64 = 1e-4;

/// Whether the (counter-clockwise, convex) polygon and the rectangle `[x0, x1] × [y0,
/// y1]` may overlap: no polygon edge separates them (the rectangle's own axes were
/// tested by the caller's bounding box). Conservative by `PIXEL_MARGIN`.
pub(crate) fn polygon_meets_rect(poly: &[(f64, f64)], x0: f64, x1: f64, y0: f64, y1: f64) -> bool {
    if poly.len() < 3 {
        return true;
    }
    let corners = [(x0, y0), (x1, y0), (x0, y1), (x1, y1)];
    for i in 0..poly.len() {
        let a = poly[i];
        let b = poly[(i + 1) % poly.len()];
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let len = (ex * ex + ey * ey).sqrt();
        if !(len > 0.0) {
            continue;
        }
        // Outward normal of a counter-clockwise edge: (ey, −ex) / len.
        let outside = corners
            .iter()
            .all(|&(x, y)| ((x - a.0) * ey - (y - a.1) * ex) / len > PIXEL_MARGIN);
        if outside {
            return false;
        }
    }
    true
}

/// The tiles (index, pixel mask) that the footprint of the hull of `points` meets
/// ([`footprint`], [`pixel_spans`]), in tile order.
fn footprint_tiles(
    proj: &Projection,
    points: &[DVec3],
    near: f64,
    tiles_x: usize,
    n_tiles: usize,
) -> Vec<(u32, u64)> {
    let t = TILE as usize;
    let (width, height) = (proj.width as usize, proj.height as usize);
    match footprint(proj, points, near) {
        Footprint::None => Vec::new(),
        Footprint::All => (0..n_tiles as u32).map(|t| (t, u64::MAX)).collect(),
        Footprint::Polygon(poly) => {
            let spans = pixel_spans(&poly, width, height);
            let Some(&(y_first, _, _)) = spans.first() else {
                return Vec::new();
            };
            let (ty0, ty1) = (y_first / t, spans[spans.len() - 1].0 / t);
            let tx0 = spans.iter().map(|s| s.1).min().unwrap_or(0) / t;
            let tx1 = spans.iter().map(|s| s.2).max().unwrap_or(0) / t;
            let row_len = tx1 - tx0 + 1;
            // The masks over the tiles of the footprint's bounding box.
            let mut local = vec![0u64; row_len * (ty1 - ty0 + 1)];
            for (y, x_lo, x_hi) in spans {
                let (ty, row) = (y / t, y % t);
                for tx in x_lo / t..=x_hi / t {
                    let lo = x_lo.max(tx * t) - tx * t;
                    let hi = x_hi.min(tx * t + t - 1) - tx * t;
                    let bits = (u64::MAX >> (63 - (hi - lo))) << (row * t + lo);
                    local[(ty - ty0) * row_len + (tx - tx0)] |= bits;
                }
            }
            // Sized exactly: a pass holds every primitive's list at once.
            let mut tiles = Vec::with_capacity(local.iter().filter(|&&m| m != 0).count());
            for (j, &mask) in local.iter().enumerate() {
                if mask != 0 {
                    let (ty, tx) = (ty0 + j / row_len, tx0 + j % row_len);
                    tiles.push(((ty * tiles_x + tx) as u32, mask));
                }
            }
            tiles
        }
    }
}

impl TileGrid {
    /// The grid of the supports `hull(item)` of `items` (as
    /// [`PrimitiveIndex::prepare_camera_grid`]), their footprints in parallel; `None` if
    /// it would hold more than `max_entries` entries.
    fn build<T: Sync>(
        proj: &Projection,
        items: &[T],
        hull: impl Fn(&T) -> (Vec<DVec3>, f64) + Sync,
        max_entries: usize,
    ) -> Option<Self> {
        let t = TILE as usize;
        let (width, height) = (proj.width as usize, proj.height as usize);
        let (tiles_x, tiles_y) = (width.div_ceil(t), height.div_ceil(t));
        let n_tiles = tiles_x * tiles_y;
        // Each primitive's (tile, mask) entries; once the count passes the cap, the
        // rest are skipped.
        let count = AtomicUsize::new(0);
        let per_item: Vec<Vec<(u32, u64)>> = items
            .par_iter()
            .map(|item| {
                if count.load(Ordering::Relaxed) > max_entries {
                    return Vec::new();
                }
                let (points, near) = hull(item);
                let tiles = footprint_tiles(proj, &points, near, tiles_x, n_tiles);
                count.fetch_add(tiles.len(), Ordering::Relaxed);
                tiles
            })
            .collect();
        if count.into_inner() > max_entries {
            return None;
        }
        let pairs = per_item
            .iter()
            .enumerate()
            .flat_map(|(i, tiles)| tiles.iter().map(move |&(t, mask)| (t, i as u32, mask)));
        // Counting sort by tile, stable: indices stay ascending within a tile.
        let mut offsets = vec![0u32; n_tiles + 1];
        for (t, _, _) in pairs.clone() {
            offsets[t as usize + 1] += 1;
        }
        for t in 0..n_tiles {
            offsets[t + 1] += offsets[t];
        }
        let mut next = offsets.clone();
        let total = offsets[n_tiles] as usize;
        let mut entries = vec![0u32; total];
        let mut masks = vec![0u64; total];
        for (t, i, mask) in pairs {
            let slot = next[t as usize] as usize;
            entries[slot] = i;
            masks[slot] = mask;
            next[t as usize] += 1;
        }
        Some(Self {
            offsets,
            entries,
            masks,
        })
    }

    fn tile(&self, t: u32) -> (&[u32], &[u64]) {
        let t = t as usize;
        let range = self.offsets[t] as usize..self.offsets[t + 1] as usize;
        (&self.entries[range.clone()], &self.masks[range])
    }
}

/// The pixels whose square `[x, x + 1] × [y, y + 1]` the convex polygon (vertices in
/// cyclic order) may meet, conservative by `PIXEL_MARGIN`, as row spans `(y, x_lo,
/// x_hi)` inside the `width × height` image, rows ascending.
///
/// A convex polygon meets the row's strip in a convex set, whose `x` range is that of
/// its vertices: the polygon's vertices inside the strip and its edges' crossings of
/// the strip's two sides. A pixel square of the row meets the polygon exactly when its
/// `x` range meets that one.
pub(crate) fn pixel_spans(
    poly: &[(f64, f64)],
    width: usize,
    height: usize,
) -> Vec<(usize, usize, usize)> {
    let m = PIXEL_MARGIN;
    let mut spans = Vec::new();
    if poly.is_empty() || width == 0 || height == 0 {
        return spans;
    }
    let (y_min, y_max) = poly
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let last_row = (height - 1) as f64;
    let (first, last) = (
        (y_min - m).floor().max(0.0),
        (y_max + m).floor().min(last_row),
    );
    if !(first <= last) {
        return spans;
    }
    // Each vertex and each edge visits only the rows near its own `y` range (one more
    // either side: the strips overlap by the margin), and tests them exactly.
    let (first, last) = (first as usize, last as usize);
    let mut ranges = vec![(f64::INFINITY, f64::NEG_INFINITY); last - first + 1];
    let rows_near = |y_lo: f64, y_hi: f64| {
        let lo = ((y_lo - 1.0 - m).floor() - 1.0).max(first as f64) as usize;
        let hi = ((y_hi + m).floor() + 1.0).min(last as f64) as usize;
        lo..=hi
    };
    let strip = |y: usize| (y as f64 - m, y as f64 + 1.0 + m);
    let mut widen = |y: usize, x: f64| {
        let (lo, hi) = &mut ranges[y - first];
        (*lo, *hi) = (lo.min(x), hi.max(x));
    };
    for (k, &a) in poly.iter().enumerate() {
        let b = poly[if k + 1 == poly.len() { 0 } else { k + 1 }];
        for y in rows_near(a.1, a.1) {
            let (y0, y1) = strip(y);
            if y0 <= a.1 && a.1 <= y1 {
                widen(y, a.0);
            }
        }
        for y in rows_near(a.1.min(b.1), a.1.max(b.1)) {
            let (y0, y1) = strip(y);
            for side in [y0, y1] {
                if (a.1 - side) * (b.1 - side) < 0.0 {
                    widen(y, a.0 + (side - a.1) * (b.0 - a.0) / (b.1 - a.1));
                }
            }
        }
    }
    // The columns `⌊lo − m⌋ ..= ⌊hi + m⌋` within the image, without `floor` (a call
    // under SSE2): a row meets the image where `hi + m ≥ 0` and `lo − m < width`, and
    // there the truncations of the clamped, non-negative ends are their floors.
    for (j, (lo, hi)) in ranges.into_iter().enumerate() {
        if lo <= hi && hi + m >= 0.0 && lo - m < width as f64 {
            let x_lo = (lo - m).max(0.0) as usize;
            let x_hi = ((hi + m) as usize).min(width - 1);
            spans.push((first + j, x_lo, x_hi));
        }
    }
    spans
}

#[cfg(test)]
mod tests {
    use super::{TILE, convex_hull, pixel_bit, pixel_spans, polygon_meets_rect};
    use crate::sampling::Rng;

    /// The spans hold every pixel whose square meets the polygon, as judged by a
    /// separating-axis test (`polygon_meets_rect`, an independent route), and only
    /// those up to the margin: every pixel of a span meets the polygon grown by 1e-3.
    #[test]
    fn pixel_spans_are_the_pixels_the_polygon_meets() {
        let mut rng = Rng::new(7, 0, 0);
        let (w, h) = (40usize, 30usize);
        for case in 0..300 {
            // Hulls of 1 to 8 points, some reaching beyond the image, some thin.
            let n = 1 + case % 8;
            let (cx, cy) = (rng.uniform() * 50.0 - 5.0, rng.uniform() * 40.0 - 5.0);
            let (sx, sy) = (
                rng.uniform() * 20.0,
                rng.uniform() * if case % 3 == 0 { 0.3 } else { 15.0 },
            );
            let points: Vec<(f64, f64)> = (0..n)
                .map(|_| {
                    (
                        cx + sx * (rng.uniform() - 0.5),
                        cy + sy * (rng.uniform() - 0.5),
                    )
                })
                .collect();
            let poly = convex_hull(points);
            let spans = pixel_spans(&poly, w, h);
            let listed = |x: usize, y: usize| {
                spans
                    .iter()
                    .any(|&(sy, lo, hi)| sy == y && lo <= x && x <= hi)
            };
            for y in 0..h {
                for x in 0..w {
                    let (x0, y0) = (x as f64, y as f64);
                    let meets = poly.len() >= 3
                        && polygon_meets_rect(&poly, x0, x0 + 1.0, y0, y0 + 1.0)
                        && poly.iter().map(|p| p.0).fold(f64::INFINITY, f64::min) <= x0 + 1.0
                        && poly.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max) >= x0
                        && poly.iter().map(|p| p.1).fold(f64::INFINITY, f64::min) <= y0 + 1.0
                        && poly.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max) >= y0;
                    if meets {
                        assert!(
                            listed(x, y),
                            "case {case}: pixel ({x}, {y}) meets {poly:?}, not in {spans:?}"
                        );
                    }
                    let e = 1e-3;
                    let near = poly.len() < 3
                        || polygon_meets_rect(&poly, x0 - e, x0 + 1.0 + e, y0 - e, y0 + 1.0 + e);
                    if listed(x, y) {
                        assert!(
                            near,
                            "case {case}: pixel ({x}, {y}) listed, far from {poly:?}"
                        );
                    }
                }
            }
            // Points of the polygon fall in listed pixels.
            for _ in 0..20 {
                let mut weights: Vec<f64> = poly.iter().map(|_| rng.uniform()).collect();
                let sum: f64 = weights.iter().sum();
                weights.iter_mut().for_each(|v| *v /= sum);
                let (px, py) = poly
                    .iter()
                    .zip(&weights)
                    .fold((0.0, 0.0), |(ax, ay), (p, v)| (ax + v * p.0, ay + v * p.1));
                if (0.0..w as f64).contains(&px) && (0.0..h as f64).contains(&py) {
                    assert!(
                        listed(px as usize, py as usize),
                        "case {case}: ({px}, {py}) in {poly:?}"
                    );
                }
            }
        }
    }

    /// A grid is built up to its cap of entries and not beyond: a square filling a
    /// 90° view of 64×64 pixels meets all 8×8 tiles (route: the geometry, the square
    /// reaching ten times past the view's edges), so it needs 64 entries; a hull
    /// reaching behind the camera meets every tile too.
    #[test]
    fn tile_grid_stops_at_its_cap() {
        use super::{Projection, TileGrid};
        use glam::DVec3;
        let camera = crate::scene::Camera {
            position: DVec3::ZERO,
            forward: DVec3::Z,
            right: DVec3::X,
            up: DVec3::Y,
            width: 64,
            height: 64,
        };
        let proj = Projection::new(&camera).expect("a regular camera");
        let c = [(-10.0, -10.0), (10.0, -10.0), (-10.0, 10.0), (10.0, 10.0)];
        let square = [(c.map(|(x, y)| DVec3::new(x, y, 1.0)).to_vec(), 0.5)];
        let hull = |h: &(Vec<DVec3>, f64)| h.clone();
        let grid = TileGrid::build(&proj, &square, hull, 64).expect("within its cap");
        assert_eq!(grid.entries.len(), 64);
        assert!(grid.masks.iter().all(|&m| m == u64::MAX));
        assert!(TileGrid::build(&proj, &square, hull, 63).is_none());
        let behind = [(vec![DVec3::new(0.0, 0.0, -1.0), DVec3::Z], 0.0)];
        let all = TileGrid::build(&proj, &behind, hull, 64).map(|g| g.entries.len());
        assert_eq!(all, Some(64));
        assert!(TileGrid::build(&proj, &behind, hull, 63).is_none());
    }

    #[test]
    fn pixel_bits_cover_a_tile_once() {
        let t = TILE as usize;
        let mut seen = 0u64;
        for y in 0..t {
            for x in 0..t {
                let bit = 1u64 << pixel_bit(x + 3 * t, y + 5 * t);
                assert_eq!(seen & bit, 0);
                seen |= bit;
            }
        }
        assert_eq!(seen, u64::MAX);
    }
}

//! Photon tracing from the lights and the photon primitives it builds: points, short
//! beams, short–short planes and volumes — only those the chosen estimator needs.
//!
//! Notation of `DESIGN.md`: segment `i` leaves `x_i` along `w_i` with sampled free-flight
//! length `ℓ_i` and actual length `t_i = min(ℓ_i, distance to the next surface)`; `Φ_i`
//! is the weight at the start of segment `i`. A plane on segment `i` has edge `a =
//! (w_i, t_i)` and edge `b = (w_{i+1}, ℓ_{i+1})` with the *unclamped* next length; where
//! segment `i` ended on a surface the collision at its end is made virtually (a
//! phase-sampled `w_{i+1}` and a fresh `ℓ_{i+1}`), so that every swept distance is
//! covered with probability `Tr`. A volume adds edge `d = (w_{i+2}, ℓ_{i+2})` the same
//! way. The kernels weight each replaced collision by `σ_s`, however the segment before
//! it ended.

use glam::DVec3;
use photon_kernels::estimator::{
    Edge, PhotonBeam, PhotonPlane, PhotonPoint, PhotonVolume, ShortEdges,
};
use photon_kernels::phase::{HenyeyGreenstein, Isotropic, Phase};
use photon_kernels::transmittance::sample_free_flight;
use rayon::prelude::*;

use crate::sampling::{Rng, cosine_hemisphere};
use crate::scene::{Scene, only_channel};
use crate::transport::sample_emission;

/// The renderer's photon plane: both edges short (it builds no long ones), so the kernel
/// stores no edge depths (112 bytes instead of 128).
pub type Plane = PhotonPlane<ShortEdges>;

/// Which primitives to build.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Needs {
    /// Photon points at medium collisions.
    pub points: bool,
    /// Beams: on every medium segment, or only on those that do not start at a medium
    /// collision (the light a plane cannot carry).
    pub beams: Coverage,
    /// Planes: on every segment, or only on those that do not start at a medium
    /// collision (the light a volume cannot carry).
    pub planes: Coverage,
    /// Volumes on every segment.
    pub volumes: bool,
}

/// On which segments a kind of primitive is built.
///
/// A plane on segment `i` carries the light whose last two medium vertices before the
/// camera are consecutive, the first on segment `i`; a volume, the last three. Light
/// whose camera vertex follows a surface (or the light) directly is what a beam on a
/// segment leaving that surface carries, and planes cannot: so the plane estimators add
/// beams on exactly those segments, and the volume estimators add planes there too.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Coverage {
    /// Not at all.
    #[default]
    None,
    /// Only on segments that start at a light or a surface, not at a medium collision.
    FromSurfaces,
    /// On every medium segment.
    All,
}

impl Coverage {
    fn wants(self, seg: &MediumSegment) -> bool {
        match self {
            Coverage::None => false,
            Coverage::FromSurfaces => !seg.after_collision,
            Coverage::All => true,
        }
    }
}

/// The range of medium-scattering orders to render, inclusive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Orders {
    /// Lowest order.
    pub min: u32,
    /// Highest order.
    pub max: u32,
}

impl Orders {
    /// Every order.
    pub const ALL: Orders = Orders {
        min: 1,
        max: u32::MAX,
    };

    /// Whether order `k` is wanted.
    pub fn contains(&self, k: u32) -> bool {
        (self.min..=self.max).contains(&k)
    }
}

/// A photon primitive with its power (per channel; the kernel weight is 1) and
/// scattering order.
#[derive(Clone, Copy, Debug)]
pub struct Stored<T> {
    /// The kernel primitive, weight 1.
    pub prim: T,
    /// `Φ` per channel.
    pub power: [f32; 3],
    /// Medium-scattering order of the light it carries.
    pub order: u8,
    /// Whether its bounds touch scene geometry (else visibility is always 1).
    pub needs_visibility: bool,
    /// The colour channel whose medium it was traced in ([`path_channel`]): the kernel
    /// evaluates it with that channel's coefficients (0 in a grey medium, where every
    /// channel has them).
    pub channel: u8,
}

impl<T> Stored<T> {
    /// The power as a vector.
    pub fn power(&self) -> DVec3 {
        DVec3::new(
            self.power[0] as f64,
            self.power[1] as f64,
            self.power[2] as f64,
        )
    }
}

/// Planes that share a colour, an order and a visibility need: consecutive in
/// [`PlaneStore::planes`], up to index `end`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneGroup {
    /// One past the last plane of the group.
    pub end: u32,
    /// The colour: the power per channel is the plane's kernel weight times this.
    pub chroma: DVec3,
    /// Medium-scattering order of the light it carries.
    pub order: u8,
    /// Whether their bounds touch scene geometry (else visibility is always 1).
    pub needs_visibility: bool,
    /// The colour channel they were traced in (see [`Stored::channel`]).
    pub channel: u8,
}

/// Photon planes at the kernel's own 112 bytes each: the grey part of the power `Φ` is
/// the kernel weight (f64), and what the renderer adds (colour, order, visibility
/// flag) is shared by a group of consecutive planes. The colour of a path is the
/// product of its light's colour and the albedos it met, so a pass has few groups.
/// Each plane has 16 bytes of [`PlaneMeta`] more: its group, and the triangles that can
/// block its shadow rays; and 36 bytes per listed triangle (its id, and where it
/// crosses the plane).
#[derive(Clone, Debug, Default)]
pub struct PlaneStore {
    /// The planes, ordered by group.
    pub planes: Vec<Plane>,
    /// The groups, in order.
    pub groups: Vec<PlaneGroup>,
    /// Per plane (also once [`planes`](Self::planes) is taken).
    pub meta: Vec<PlaneMeta>,
    /// The triangle lists of [`PlaneMeta`], concatenated.
    pub blocker_ids: Vec<u32>,
    /// Beside [`blocker_ids`](Self::blocker_ids): the crossings of each plane's listed
    /// triangles with it, packed at the start of its range ([`InPlaneBlockers`]),
    /// formed once at tracing for all the plane's shadow rays.
    crossings: Vec<Crossing>,
}

/// A plane's group and the triangles that can block its shadow rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlaneMeta {
    /// Its group, an index into [`PlaneStore::groups`].
    pub group: u32,
    /// Where its triangle list starts in [`PlaneStore::blocker_ids`], and its
    /// crossings in [`PlaneStore::crossings`].
    first: u32,
    /// Its length; `u32::MAX` if the list was too long to keep (its shadow rays use the
    /// scene's BVH).
    len: u32,
    /// How many of the listed triangles cross the plane ([`PlaneStore::crossings`]).
    crossings: u32,
}

/// What can block the shadow rays of a plane (or a volume).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Blockers<'a> {
    /// Nothing: visibility is 1 without a ray.
    None,
    /// At most these triangles: a shadow ray is tested against them alone.
    Triangles(&'a [u32]),
    /// Any triangle of the scene: a shadow ray through the BVH.
    Scene,
}

impl<'a> Blockers<'a> {
    /// Whether a shadow ray must be traced at all.
    pub fn any(&self) -> bool {
        !matches!(self, Blockers::None)
    }

    /// Whether the shadow ray from `origin` along the unit `dir` for `dist` is
    /// unblocked: no ray for [`Blockers::None`], the BVH's own exact test on the listed
    /// triangles alone, or a ray through the BVH in which medium boundaries block too
    /// (a plane or volume point reached through the outside of a convex bounded medium
    /// carries no light of these estimators).
    pub fn visible(&self, scene: &Scene, origin: DVec3, dir: DVec3, dist: f64) -> bool {
        match *self {
            Blockers::None => true,
            Blockers::Triangles(ids) => {
                let ray = crate::scene::bvh::ShadowSegment::new(origin, dir, dist);
                !ids.iter()
                    .any(|&t| ray.blocked_by(&scene.triangles[t as usize]))
            }
            Blockers::Scene => !scene.occluded_or_leaves(origin, dir, dist),
        }
    }
}

/// What one primitive's shadow rays are tested against, formed once per batch: its
/// [`Blockers`], or for a plane with a triangle list that list read in the plane
/// ([`InPlaneBlockers`], from [`PlaneStore::shadow_test`]).
#[derive(Clone, Copy, Debug)]
pub enum ShadowTest<'a> {
    /// The blockers as listed (no list, a list, or the scene).
    Blockers(Blockers<'a>),
    /// A plane's list, in the plane's coordinates.
    InPlane(InPlaneBlockers<'a>),
}

impl<'a> ShadowTest<'a> {
    /// Whether a shadow ray must be tested at all.
    pub fn any(&self) -> bool {
        match self {
            Self::Blockers(b) => b.any(),
            Self::InPlane(_) => true,
        }
    }

    /// Whether the shadow ray from `origin` along the unit `dir` for `dist` is
    /// unblocked ([`Blockers::visible`], [`InPlaneBlockers::visible`]).
    pub fn visible(&self, scene: &Scene, origin: DVec3, dir: DVec3, dist: f64) -> bool {
        match self {
            Self::Blockers(b) => b.visible(scene, origin, dir, dist),
            Self::InPlane(list) => list.visible(origin, dist),
        }
    }
}

/// A plane's listed blockers where they cross its plane, in its coordinates `(α, β)`,
/// for all its shadow rays (the crossings formed once, when the plane is stored).
///
/// A shadow ray of the plane runs inside it, from `(α, 0)` on edge `a` to `(α, β)`
/// along `b`; a triangle that crosses the plane does so in a segment, and blocks the
/// ray exactly when that segment meets it at some `β' ∈ (0, β)`, the segment's ends
/// inclusive — the ray–triangle test's own conditions, read in the plane. So this is
/// the same exact test as [`Blockers::visible`] on the list, up to rounding (a
/// triangle in the plane, or crossing it along a ray's direction, blocks neither).
/// They differ on sets of measure zero: rays that start exactly on the edges `α = 0`
/// or `α = 1` (where the 3D test rounds either way as well), and a triangle that
/// touches the plane at one vertex only (not listed here; the 3D test's edges are
/// inclusive).
#[derive(Clone, Copy, Debug)]
pub struct InPlaneBlockers<'a> {
    plane: &'a Plane,
    inv_len_b: f64,
    crossings: &'a [Crossing],
}

/// Where a triangle crosses a plane: `β(α) = beta_lo + (α − alpha_lo) slope` for
/// `α ∈ [alpha_lo, alpha_hi]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Crossing {
    alpha_lo: f64,
    alpha_hi: f64,
    beta_lo: f64,
    slope: f64,
}

impl InPlaneBlockers<'_> {
    /// Whether the plane's shadow ray from `origin` (on edge `a`) for `dist` along `w_b`
    /// is unblocked. (Inlined into its one caller, the plane loop's visibility
    /// closure: called there, it costs the render about 3 % more instructions.)
    #[inline(always)]
    pub fn visible(&self, origin: DVec3, dist: f64) -> bool {
        let alpha = self.plane.frame().coordinates(origin).0;
        let beta = dist * self.inv_len_b;
        !self.crossings.iter().any(|c| {
            let at = c.beta_lo + (alpha - c.alpha_lo) * c.slope;
            alpha >= c.alpha_lo && alpha <= c.alpha_hi && at > 0.0 && at < beta
        })
    }
}

/// The segment in which triangle `t` crosses the plane of `plane`, in its `(α, β)`;
/// `None` if it only touches it, lies in it, or crosses it along `w_b` (zero `α`
/// extent: no shadow ray can cross it).
fn crossing(plane: &Plane, t: &crate::scene::Triangle) -> Option<Crossing> {
    let f = plane.frame();
    let (v, h) = vertex_heights(f, t);
    let mut ends = [(0.0, 0.0); 3];
    let mut k = 0;
    for i in 0..3 {
        let x = if h[i] == 0.0 {
            v[i]
        } else if let Some(x) = edge_at_height(&v, &h, i, (i + 1) % 3, 0.0) {
            x
        } else {
            continue;
        };
        let (alpha, beta, _) = f.coordinates(x);
        ends[k] = (alpha, beta);
        k += 1;
    }
    if k != 2 {
        return None;
    }
    let (lo, hi) = if ends[0].0 <= ends[1].0 {
        (ends[0], ends[1])
    } else {
        (ends[1], ends[0])
    };
    (hi.0 > lo.0).then(|| Crossing {
        alpha_lo: lo.0,
        alpha_hi: hi.0,
        beta_lo: lo.1,
        slope: (hi.1 - lo.1) / (hi.0 - lo.0),
    })
}

/// A triangle's vertices and their heights `(x − p)·n̂` above the plane of `f`.
fn vertex_heights(
    f: &photon_kernels::geometry::Parallelogram,
    t: &crate::scene::Triangle,
) -> ([DVec3; 3], [f64; 3]) {
    let v = [t.p0, t.p0 + t.e1, t.p0 + t.e2];
    (v, v.map(|p| f.coordinates(p).2))
}

/// Where the triangle edge from `v[a]` to `v[b]` (heights `h`) crosses the height
/// `level`, strictly between its ends.
fn edge_at_height(v: &[DVec3; 3], h: &[f64; 3], a: usize, b: usize, level: f64) -> Option<DVec3> {
    let (ha, hb) = (h[a] - level, h[b] - level);
    (ha * hb < 0.0).then(|| v[a] + (v[b] - v[a]) * (ha / (h[a] - h[b])))
}

/// Longest triangle list kept per plane; a plane touching more triangles traces its
/// shadow rays through the BVH.
pub const MAX_BLOCKERS: usize = 12;

impl PlaneStore {
    /// The group of plane `i`.
    pub fn group(&self, i: u32) -> &PlaneGroup {
        &self.groups[self.meta[i as usize].group as usize]
    }

    /// The test for the shadow rays of plane `i`, which is `plane`: its listed
    /// triangles read in its own coordinates ([`InPlaneBlockers`]), or its
    /// [`blockers`](Self::blockers) (none, or the scene).
    pub fn shadow_test<'a>(&'a self, i: u32, plane: &'a Plane) -> ShadowTest<'a> {
        let m = self.meta[i as usize];
        match self.blockers(i) {
            Blockers::Triangles(_) => ShadowTest::InPlane(InPlaneBlockers {
                plane,
                inv_len_b: 1.0 / plane.frame().edge_b().length(),
                crossings: &self.crossings[m.first as usize..(m.first + m.crossings) as usize],
            }),
            blockers => ShadowTest::Blockers(blockers),
        }
    }

    /// What can block the shadow rays of plane `i`.
    pub fn blockers(&self, i: u32) -> Blockers<'_> {
        let m = self.meta[i as usize];
        match m.len {
            0 => Blockers::None,
            u32::MAX => Blockers::Scene,
            n => Blockers::Triangles(&self.blocker_ids[m.first as usize..(m.first + n) as usize]),
        }
    }

    /// How many planes.
    pub fn len(&self) -> usize {
        self.meta.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.meta.is_empty()
    }
}

/// What groups a plane while tracing: colour bits, order, visibility need.
type PlaneKey = ([u64; 3], u8, bool, u8);

/// A plane's blockers while tracing: up to [`MAX_BLOCKERS`] triangles, or (`len` above
/// that) too many to list.
#[derive(Clone, Copy, Debug)]
struct TracedBlockers {
    len: u8,
    ids: [u32; MAX_BLOCKERS],
}

impl TracedBlockers {
    const MANY: u8 = MAX_BLOCKERS as u8 + 1;

    fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn push(&mut self, id: u32) -> bool {
        if (self.len as usize) < MAX_BLOCKERS {
            self.ids[self.len as usize] = id;
            self.len += 1;
            true
        } else {
            self.len = Self::MANY;
            false
        }
    }
}

/// Everything one pass of photon tracing built.
#[derive(Default)]
pub struct PhotonMap {
    /// Photon points.
    pub points: Vec<Stored<PhotonPoint>>,
    /// Photon beams (short).
    pub beams: Vec<Stored<PhotonBeam>>,
    /// Photon planes (short–short).
    pub planes: PlaneStore,
    /// Planes as traced, with their group keys (grouped by [`trace`]).
    traced_planes: Vec<(PlaneKey, Plane, TracedBlockers)>,
    /// Photon volumes.
    pub volumes: Vec<Stored<PhotonVolume>>,
    /// Statistics.
    pub stats: TraceStats,
}

/// Counts from photon tracing.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct TraceStats {
    /// Photon paths traced.
    pub paths: u64,
    /// Medium segments.
    pub segments: u64,
    /// Planes that were degenerate and fell back to a beam from a point on edge `a`.
    pub plane_fallbacks: u64,
    /// Volumes that were degenerate and fell back to a plane from a point on edge `a`.
    pub volume_fallbacks: u64,
    /// Planes and volumes built.
    pub planes_and_volumes: u64,
    /// Of those, how many touch no geometry (their visibility is skipped).
    pub visibility_free: u64,
    /// Planes whose shadow rays are tested against a list of triangles (not the BVH).
    pub blocker_lists: u64,
    /// The triangles in those lists.
    pub blocker_triangles: u64,
}

impl TraceStats {
    /// Adds another set of counts to these.
    pub fn add(&mut self, o: &TraceStats) {
        self.paths += o.paths;
        self.segments += o.segments;
        self.plane_fallbacks += o.plane_fallbacks;
        self.volume_fallbacks += o.volume_fallbacks;
        self.planes_and_volumes += o.planes_and_volumes;
        self.visibility_free += o.visibility_free;
        self.blocker_lists += o.blocker_lists;
        self.blocker_triangles += o.blocker_triangles;
    }
}

/// The settings of photon tracing.
#[derive(Clone, Copy, Debug)]
pub struct TraceSettings {
    /// Paths to trace.
    pub paths: u64,
    /// Primitives to build.
    pub needs: Needs,
    /// Orders to keep.
    pub orders: Orders,
    /// Seed.
    pub seed: u64,
    /// Pass index (a separate random stream per pass).
    pub pass: u64,
    /// Path length limit (vertices).
    pub max_depth: u32,
}

/// Traces `settings.paths` photon paths in parallel and builds the primitives.
/// Deterministic for a given seed and pass, whatever the thread count: paths are
/// traced in fixed chunks and concatenated in order.
///
/// # Panics
///
/// For a chromatic medium and 1 or 2 paths: a channel would get none
/// ([`path_channel`]; the command line refuses it with a message).
pub fn trace(scene: &Scene, settings: &TraceSettings) -> PhotonMap {
    if settings.paths > 0
        && let Err(e) = check_paths(scene, settings.paths)
    {
        panic!("{e}");
    }
    const CHUNK: u64 = 256;
    let chunks = settings.paths.div_ceil(CHUNK);
    let parts: Vec<PhotonMap> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut map = PhotonMap::default();
            for i in c * CHUNK..((c + 1) * CHUNK).min(settings.paths) {
                let mut rng = Rng::new(
                    settings.seed,
                    settings.pass.wrapping_mul(2).wrapping_add(1),
                    i,
                );
                let channel = path_channel(scene, i, settings.paths);
                match scene.medium.and_then(|m| m.hg()) {
                    Some(hg) => trace_path::<HenyeyGreenstein>(
                        scene, hg, channel, settings, &mut rng, &mut map,
                    ),
                    None => trace_path::<Isotropic>(
                        scene, Isotropic, channel, settings, &mut rng, &mut map,
                    ),
                }
            }
            map
        })
        .collect();
    let mut map = PhotonMap::default();
    let scale = 1.0 / settings.paths.max(1) as f64;
    for part in parts {
        map.points.extend(part.points);
        map.beams.extend(part.beams);
        map.traced_planes.extend(part.traced_planes);
        map.volumes.extend(part.volumes);
        map.stats.add(&part.stats);
    }
    let rescale = |p: &mut [f32; 3]| p.iter_mut().for_each(|c| *c = (*c as f64 * scale) as f32);
    map.points.iter_mut().for_each(|p| rescale(&mut p.power));
    map.beams.iter_mut().for_each(|p| rescale(&mut p.power));
    map.volumes.iter_mut().for_each(|p| rescale(&mut p.power));
    // Group the planes: a stable sort keeps the traced order within a group.
    let mut traced = std::mem::take(&mut map.traced_planes);
    traced.sort_by_key(|t| t.0);
    let mut store = PlaneStore {
        planes: Vec::with_capacity(traced.len()),
        groups: Vec::new(),
        meta: Vec::with_capacity(traced.len()),
        blocker_ids: Vec::new(),
        crossings: Vec::new(),
    };
    for (i, (key, plane, blockers)) in traced.into_iter().enumerate() {
        let (bits, order, needs_visibility, channel) = key;
        let group = PlaneGroup {
            end: i as u32 + 1,
            chroma: DVec3::from_array(bits.map(f64::from_bits)),
            order,
            needs_visibility,
            channel,
        };
        match store.groups.last_mut() {
            Some(g)
                if plane_key(g.chroma, g.order.into(), g.needs_visibility, g.channel) == key =>
            {
                g.end = group.end;
            }
            _ => store.groups.push(group),
        }
        let first = store.blocker_ids.len() as u32;
        let (len, crossings) = if blockers.len == TracedBlockers::MANY {
            (u32::MAX, 0)
        } else {
            let ids = &blockers.ids[..blockers.len as usize];
            store.blocker_ids.extend_from_slice(ids);
            let crossed = ids
                .iter()
                .filter_map(|&t| crossing(&plane, &scene.triangles[t as usize]));
            let n_before = store.crossings.len();
            store.crossings.extend(crossed);
            let crossings = store.crossings.len() - n_before;
            // Padding to the list's length keeps both vectors indexed by `first`.
            store
                .crossings
                .resize(store.blocker_ids.len(), Crossing::default());
            map.stats.blocker_lists += u64::from(!ids.is_empty());
            map.stats.blocker_triangles += ids.len() as u64;
            (ids.len() as u32, crossings as u32)
        };
        store.meta.push(PlaneMeta {
            group: store.groups.len() as u32 - 1,
            first,
            len,
            crossings,
        });
        store.planes.push(plane);
    }
    map.planes = store;
    map
}

/// `Err` with the reason where a pass of `paths` photon paths leaves a colour channel
/// of the scene's medium without any ([`path_channel`]): fewer than 3 in a chromatic
/// medium.
pub fn check_paths(scene: &Scene, paths: u64) -> Result<(), String> {
    if scene.medium.is_some_and(|m| !m.is_grey()) && paths < 3 {
        return Err(format!(
            "a chromatic medium needs at least 3 photon paths a pass (one per colour channel), got {paths}"
        ));
    }
    Ok(())
}

/// The colour channel photon path `i` of `paths` carries and the factor on its power
/// there; `None` (all channels, factor 1) in a grey medium.
///
/// In a chromatic medium each path carries one channel and is traced with that
/// channel's `σ_s`, `σ_t`, so that every primitive it builds is an ordinary
/// one-medium primitive (short edges of decay 0, one kernel evaluation per query, 112
/// bytes a plane) instead of one whose edges decay at three rates. Path `i` carries
/// channel `i mod 3`, scaled by `N / n_c` with `n_c` the paths of the pass that carry
/// channel `c`: each channel's estimate is the mean over its own paths, unbiased for
/// any `N`, and every channel gets a third of the paths exactly (stratified, rather
/// than a third on average). The price is colour noise: each channel has a third of
/// the photons. A pass of fewer than 3 paths leaves a channel without any (the
/// command line refuses it).
pub fn path_channel(scene: &Scene, i: u64, paths: u64) -> Option<(usize, f64)> {
    if scene.medium.is_none_or(|m| m.is_grey()) {
        return None;
    }
    let c = (i % 3) as usize;
    let carrying = (paths + 2 - c as u64) / 3;
    Some((c, paths as f64 / carrying as f64))
}

fn to_f32(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// One medium segment of the path.
#[derive(Clone, Copy)]
struct MediumSegment {
    start: DVec3,
    dir: DVec3,
    /// Actual length `t_i`.
    length: f64,
    /// Weight `Φ_i` at the start.
    power: DVec3,
    /// The same as `grey · chroma` divided by the path count, for planes: `grey` carries
    /// every grey factor, `chroma` the light's colour and the albedos.
    grey: f64,
    chroma: DVec3,
    /// Medium collisions before the segment (`m_i`).
    prior: u32,
    /// The channel the path carries ([`path_channel`]; 0 in a grey medium).
    channel: u8,
    /// That channel's `σ_s`.
    sigma_s: f64,
    /// Whether the segment starts at a medium collision.
    after_collision: bool,
}

/// A direction and unclamped free-flight length for a swept edge.
#[derive(Clone, Copy)]
struct Sweep {
    dir: DVec3,
    length: f64,
}

fn trace_path<P: Phase>(
    scene: &Scene,
    phase: P,
    channel: Option<(usize, f64)>,
    settings: &TraceSettings,
    rng: &mut Rng,
    map: &mut PhotonMap,
) {
    map.stats.paths += 1;
    let Some(medium) = scene.medium else { return };
    let c = channel.map_or(0, |(c, _)| c);
    let (sigma_t, sigma_s) = (medium.sigma_t()[c], medium.sigma_s[c]);
    let (needs, orders) = (settings.needs, settings.orders);
    let emission = sample_emission(scene, rng);
    let (mut x, mut w) = (emission.origin, emission.dir);
    let mut power = match channel {
        Some((c, weight)) => only_channel(emission.power, c, weight),
        None => emission.power,
    };
    let peak = power.max_element();
    let (mut grey, mut chroma) = if peak > 0.0 {
        (peak / settings.paths.max(1) as f64, power / peak)
    } else {
        (0.0, DVec3::ONE)
    };
    let mut skip = emission.triangle;
    let mut inside = scene.in_medium(x);
    let mut prior = 0u32;
    let mut after_collision = false;
    // The sweep sampled at the last collision: the real path's next segment, and the
    // plane's edge b of the segment before.
    let mut pending: Option<Sweep> = None;
    // The segment whose volume waits for the sweep after its edge b.
    let mut waiting: Option<(MediumSegment, Sweep)> = None;
    let sweep = |from: DVec3, rng: &mut Rng| Sweep {
        dir: phase.sample(from, rng.pair()).unwrap_or(from).normalize(),
        length: sample_free_flight(sigma_t, rng.uniform()).unwrap_or(f64::INFINITY),
    };

    for depth in 0..settings.max_depth {
        if prior >= orders.max {
            break; // Nothing this path builds from here on is wanted.
        }
        let hit = if inside && sigma_t > 0.0 {
            let ell = match pending.take() {
                Some(s) => s.length,
                None => sample_free_flight(sigma_t, rng.uniform()).unwrap_or(f64::INFINITY),
            };
            let hit = scene.first_hit(x, w, ell, skip);
            let seg = MediumSegment {
                start: x,
                dir: w,
                length: hit.map_or(ell, |h| h.t),
                power,
                grey,
                chroma,
                prior,
                channel: c as u8,
                sigma_s,
                after_collision,
            };
            after_collision = hit.is_none();
            map.stats.segments += 1;
            emit_beam(&seg, needs, orders, map);
            // The sweep after this segment: real at a collision, virtual at a surface.
            let next = sweep(w, rng);
            emit_plane(scene, &seg, next, needs, orders, rng, map);
            if let Some((older, b)) = waiting.take() {
                emit_volume(scene, &older, b, next, needs, orders, rng, map);
            }
            if hit.is_some() {
                let d = sweep(next.dir, rng);
                emit_volume(scene, &seg, next, d, needs, orders, rng, map);
            } else {
                // A collision at the end of the segment.
                let y = x + w * seg.length;
                prior += 1;
                if needs.points
                    && orders.contains(prior)
                    && let Some(p) = PhotonPoint::new(y, w, 1.0)
                {
                    map.points.push(Stored {
                        prim: p,
                        power: to_f32(power),
                        order: prior as u8,
                        needs_visibility: false,
                        channel: c as u8,
                    });
                }
                waiting = Some((seg, next));
                pending = Some(next);
                x = y;
                w = next.dir;
                skip = None;
                power *= sigma_s / sigma_t;
                grey *= sigma_s / sigma_t;
            }
            hit
        } else {
            let hit = scene.first_hit(x, w, f64::INFINITY, skip);
            if hit.is_none() {
                break;
            }
            hit
        };
        if let Some(h) = hit {
            x += w * h.t;
            skip = Some(h.triangle);
            if scene.is_boundary(h.triangle) {
                inside = !inside;
                continue;
            }
            if !bounce(scene, h.triangle, &mut w, &mut power, &mut chroma, rng) {
                break;
            }
        }
        // Russian roulette after a few vertices, on the channel maximum.
        if depth >= 3 {
            let q = power.max_element().min(1.0);
            if rng.uniform() >= q {
                break;
            }
            power /= q;
            grey /= q;
        }
    }
    if let Some((older, b)) = waiting.take() {
        let d = sweep(b.dir, rng);
        emit_volume(scene, &older, b, d, needs, orders, rng, map);
    }
}

/// Diffuse bounce off triangle `tri`: cosine-sampled direction on the side the photon
/// came from, weight times albedo. False if the albedo is zero, or leaves no power (a
/// path that carries one channel of a chromatic medium, where that channel's albedo is
/// 0).
fn bounce(
    scene: &Scene,
    tri: u32,
    w: &mut DVec3,
    power: &mut DVec3,
    chroma: &mut DVec3,
    rng: &mut Rng,
) -> bool {
    let t = &scene.triangles[tri as usize];
    let albedo = scene.materials[t.material as usize].albedo;
    if albedo == DVec3::ZERO {
        return false;
    }
    let n = if t.normal.dot(*w) < 0.0 {
        t.normal
    } else {
        -t.normal
    };
    *w = cosine_hemisphere(n, rng.pair());
    *power *= albedo;
    *chroma *= albedo;
    *power != DVec3::ZERO
}

fn emit_beam(seg: &MediumSegment, needs: Needs, orders: Orders, map: &mut PhotonMap) {
    let order = seg.prior + 1;
    if needs.beams.wants(seg)
        && orders.contains(order)
        && let Some(b) = PhotonBeam::new(seg.start, Edge::short(seg.dir, seg.length), 1.0)
    {
        map.beams.push(Stored {
            prim: b,
            power: to_f32(seg.power),
            order: order as u8,
            needs_visibility: false,
            channel: seg.channel,
        });
    }
}

fn emit_plane(
    scene: &Scene,
    seg: &MediumSegment,
    b: Sweep,
    needs: Needs,
    orders: Orders,
    rng: &mut Rng,
    map: &mut PhotonMap,
) {
    let order = seg.prior + 2;
    let usable = b.length.is_finite() && seg.length > 0.0;
    if !(needs.planes.wants(seg) && orders.contains(order) && usable) {
        return;
    }
    match Plane::short(
        seg.start,
        Edge::short(seg.dir, seg.length),
        Edge::short(b.dir, b.length),
        seg.grey,
    ) {
        Some(plane) => {
            let blockers = plane_blockers(scene, &plane);
            let needs_visibility = !blockers.is_empty();
            map.stats.planes_and_volumes += 1;
            map.stats.visibility_free += u64::from(!needs_visibility);
            map.traced_planes.push((
                plane_key(seg.chroma, order, needs_visibility, seg.channel),
                plane,
                blockers,
            ));
        }
        None => {
            // Degenerate (decided on directions alone): a beam along b from a uniform
            // point of edge a carries the same light, weight σ_s t_a.
            map.stats.plane_fallbacks += 1;
            let u = rng.uniform() * seg.length;
            if let Some(beam) =
                PhotonBeam::new(seg.start + seg.dir * u, Edge::short(b.dir, b.length), 1.0)
            {
                let power = seg.power * (seg.sigma_s * seg.length);
                map.beams.push(Stored {
                    prim: beam,
                    power: to_f32(power),
                    order: order as u8,
                    needs_visibility: true,
                    channel: seg.channel,
                });
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn emit_volume(
    scene: &Scene,
    seg: &MediumSegment,
    b: Sweep,
    d: Sweep,
    needs: Needs,
    orders: Orders,
    rng: &mut Rng,
    map: &mut PhotonMap,
) {
    let order = seg.prior + 3;
    let usable = b.length.is_finite() && d.length.is_finite() && seg.length > 0.0;
    if !(needs.volumes && orders.contains(order) && usable) {
        return;
    }
    let (ea, eb, ed) = (
        Edge::short(seg.dir, seg.length),
        Edge::short(b.dir, b.length),
        Edge::short(d.dir, d.length),
    );
    match PhotonVolume::new(seg.start, ea, eb, ed, 1.0) {
        Some(volume) => {
            let corners = volume.frame().corners();
            let (lo, hi) = bounds(&corners);
            let needs_visibility = scene.bvh.touches(lo, hi);
            map.stats.planes_and_volumes += 1;
            map.stats.visibility_free += u64::from(!needs_visibility);
            map.volumes.push(Stored {
                prim: volume,
                power: to_f32(seg.power),
                order: order as u8,
                needs_visibility,
                channel: seg.channel,
            });
        }
        None => {
            map.stats.volume_fallbacks += 1;
            let u = rng.uniform() * seg.length;
            let origin = seg.start + seg.dir * u;
            if let Some(plane) = Plane::short(origin, eb, ed, seg.grey * (seg.sigma_s * seg.length))
            {
                let blockers = plane_blockers(scene, &plane);
                map.traced_planes.push((
                    plane_key(seg.chroma, order, !blockers.is_empty(), seg.channel),
                    plane,
                    blockers,
                ));
            }
        }
    }
}

/// The triangles that can block a shadow ray of the plane: its rays run inside the
/// parallelogram, so only a triangle that comes within a margin of it, and whose plane
/// separates two of its corners by more than the margin, can. Triangles
/// whose box touches the plane's box are tested: the part of the triangle
/// within `m` of the plane (clipped at heights `±m`), in plane coordinates, against the
/// unit square widened by `m`. The margin `m` (1e-9 of the coordinates) and the polygon
/// test's own far exceed the rounding of the exact ray–triangle test, so a shadow ray
/// tested against these triangles alone (with the same exact test) is blocked exactly
/// when one through the BVH is, except a ray that crosses a triangle's plane by less
/// than `m` where the parallelogram only touches it (its corners all within `m` of one
/// side): such a wall is not listed, and its rounding-level self-occlusion is
/// dropped. Medium boundaries count where a bounded medium's shadow rays stop at them
/// (`Scene::occluded_or_leaves`).
fn plane_blockers(scene: &Scene, plane: &Plane) -> TracedBlockers {
    let f = plane.frame();
    let corners = f.corners();
    let (lo, hi) = bounds(&corners);
    let scale = lo.abs().max(hi.abs()).max_element().max(1e-300);
    let m = 1e-9 * scale;
    let bounded = scene.medium.is_some_and(|m| m.bounded);
    let mut found = TracedBlockers {
        len: 0,
        ids: [0; MAX_BLOCKERS],
    };
    let may_block = |i: u32| {
        if !bounded && scene.is_boundary(i) {
            return false;
        }
        let t = &scene.triangles[i as usize];
        let (v, d) = vertex_heights(f, t);
        if d.iter().all(|&d| d > m) || d.iter().all(|&d| d < -m) {
            return false;
        }
        // Every shadow ray runs inside the parallelogram, so it crosses the triangle's
        // plane only where that plane separates two of its corners by more than the
        // margin: a wall that the parallelogram only touches (at the corner where the
        // photon's first edge ended on it, the second pointing away) cannot block.
        let side = corners.map(|c| t.normal.dot(c - t.p0));
        if side.iter().all(|&h| h >= -m) || side.iter().all(|&h| h <= m) {
            return false;
        }
        // The triangle within the slab |h| ≤ m: its vertices there, and where its
        // edges cross h = ±m.
        let mut pts: Vec<DVec3> = Vec::with_capacity(9);
        for k in 0..3 {
            let (a, b) = (k, (k + 1) % 3);
            if d[a].abs() <= m {
                pts.push(v[a]);
            }
            pts.extend(
                [-m, m]
                    .into_iter()
                    .filter_map(|l| edge_at_height(&v, &d, a, b, l)),
            );
        }
        if pts.is_empty() {
            return true; // cannot happen with the sign test above; stay conservative
        }
        let area = f.area();
        let e = m * (f.edge_a().length().max(f.edge_b().length()) / area) * 4.0;
        let uv: Vec<(f64, f64)> = pts
            .iter()
            .map(|&p| {
                let (alpha, beta, _) = f.coordinates(p);
                (alpha, beta)
            })
            .collect();
        if uv.iter().any(|&(a, b)| !(a.is_finite() && b.is_finite())) {
            return true;
        }
        let (mut u0, mut u1, mut v0, mut v1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &(a, b) in &uv {
            (u0, u1, v0, v1) = (u0.min(a), u1.max(a), v0.min(b), v1.max(b));
        }
        if u1 < -e || u0 > 1.0 + e || v1 < -e || v0 > 1.0 + e {
            return false;
        }
        let hull = crate::query::convex_hull(uv);
        crate::query::polygon_meets_rect(&hull, -e, 1.0 + e, -e, 1.0 + e)
    };
    scene
        .bvh
        .for_each_touching(lo, hi, |i| !may_block(i) || found.push(i));
    found
}

fn plane_key(chroma: DVec3, order: u32, needs_visibility: bool, channel: u8) -> PlaneKey {
    (
        chroma.to_array().map(f64::to_bits),
        order as u8,
        needs_visibility,
        channel,
    )
}

/// The axis-aligned bounds of points.
pub fn bounds(points: &[DVec3]) -> (DVec3, DVec3) {
    points.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

/// Bytes per stored primitive by kind (kernel primitive, power, order, flag): points,
/// beams, planes (the kernel's plane and its [`PlaneMeta`], without the blocker lists
/// of 36 bytes a triangle: see [`PlaneStore`]), volumes.
pub const BYTES_PER_PRIMITIVE: [usize; 4] = [
    std::mem::size_of::<Stored<PhotonPoint>>(),
    std::mem::size_of::<Stored<PhotonBeam>>(),
    std::mem::size_of::<Plane>() + std::mem::size_of::<PlaneMeta>(),
    std::mem::size_of::<Stored<PhotonVolume>>(),
];

const _: () = assert!(std::mem::size_of::<Plane>() + std::mem::size_of::<PlaneMeta>() <= 128);

#[cfg(test)]
mod tests {
    use super::*;

    /// In a chromatic medium each channel's path weights add up to the pass's path
    /// count, by counting the paths of each channel (the weight's own formula is
    /// `N / ⌈(N − c) / 3⌉`); in a grey one no path is given a channel.
    #[test]
    fn each_channels_paths_weigh_as_many_as_the_pass() {
        let text = crate::scene::builtin_text("cornell-fog").expect("built in");
        let chromatic = text.replace("sigma_s = 0.9", "sigma_s = [0.9, 0.5, 0.2]");
        let scene = Scene::from_text(&chromatic, "rgb", None).expect("loads");
        for n in 3..200u64 {
            let mut total = [0.0; 3];
            let mut count = [0u64; 3];
            for i in 0..n {
                let (c, w) = path_channel(&scene, i, n).expect("chromatic");
                assert_eq!(c as u64, i % 3);
                total[c] += w;
                count[c] += 1;
            }
            for c in 0..3 {
                assert!(
                    (total[c] - n as f64).abs() <= 1e-12 * n as f64,
                    "n = {n}: {total:?}"
                );
                assert!(count[c].abs_diff(n / 3) <= 1, "n = {n}: {count:?}");
            }
        }
        let grey = Scene::from_text(text, "grey", None).expect("loads");
        assert_eq!(path_channel(&grey, 5, 10), None);
    }
}

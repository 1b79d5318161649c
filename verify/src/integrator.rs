//! The estimators on full scenes: one render pass of any photon estimator, and the
//! reference volumetric path tracer `pt`, over the same decomposition of the image.
//!
//! A camera ray's radiance is split by where its light last scattered before the
//! camera: in the medium along the primary ray (the *volume* component, which each
//! estimator computes its own way) or on the first surface it meets (the *surface*
//! component, the same path tracing for every estimator, weighted by the camera
//! transmittance in closed form). `--volume-only` renders the first alone.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use glam::DVec3;
use photon_kernels::control_variate::ChordSampling;
use photon_kernels::estimator::{
    Medium as KMedium, PlaneView, ShortEdges, bb1d, pb2d, pb3d, pp3d, qb0d, qb1d_from, vb, vp0d,
};
use photon_kernels::geometry::Segment;
use photon_kernels::kernel::Kernel;
use photon_kernels::phase::{Isotropic, Phase};
use photon_kernels::transmittance::{
    chord_integral, sample_chord, sample_free_flight, transmittance,
};
use rayon::prelude::*;

use crate::photon::{
    self, Blockers, Coverage, Needs, Orders, PhotonMap, PlaneStore, ShadowTest, Stored,
    TraceSettings, TraceStats,
};
use crate::query::{PrimitiveIndex, Projection, TILE, TILE_PIXELS, pixel_bit};
use crate::sampling::{Rng, cosine_hemisphere};
use crate::scene::Scene;
use crate::transport::{area_light_pdf, sample_light};

/// An estimator, by its command-line name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Estimator {
    /// Reference volumetric path tracer with next-event estimation.
    Pt,
    /// Point × point, 3D blur.
    Pp3d,
    /// Point × beam, 2D blur.
    Pb2d,
    /// Point × beam, 3D blur (chord).
    Pb3d,
    /// Beam × beam, 1D blur.
    Bb1d,
    /// Plane × beam, unblurred.
    Qb0d,
    /// Plane × beam, 1D blur (control variate by default).
    Qb1d,
    /// Volume × point, unblurred.
    Vp0d,
    /// Volume × beam, unblurred (chord).
    Vb,
}

impl Estimator {
    /// Every estimator with its name.
    pub const ALL: [(Estimator, &'static str); 9] = [
        (Estimator::Pt, "pt"),
        (Estimator::Pp3d, "pp3d"),
        (Estimator::Pb2d, "pb2d"),
        (Estimator::Pb3d, "pb3d"),
        (Estimator::Bb1d, "bb1d"),
        (Estimator::Qb0d, "qb0d"),
        (Estimator::Qb1d, "qb1d"),
        (Estimator::Vp0d, "vp0d"),
        (Estimator::Vb, "vb"),
    ];

    /// Parses a name; the error lists the valid ones.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .iter()
            .find(|(_, n)| *n == name)
            .map(|(e, _)| *e)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|(_, n)| *n).collect();
                format!(
                    "unknown estimator `{name}`; valid estimators: {}",
                    names.join(", ")
                )
            })
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(e, _)| *e == self)
            .map(|(_, n)| *n)
            .unwrap_or("?")
    }

    /// The blur dimension, which sets the progressive radius exponent (0: unblurred).
    pub fn blur_dimension(self) -> u32 {
        match self {
            Estimator::Pp3d | Estimator::Pb3d => 3,
            Estimator::Pb2d => 2,
            Estimator::Bb1d | Estimator::Qb1d => 1,
            Estimator::Pt | Estimator::Qb0d | Estimator::Vp0d | Estimator::Vb => 0,
        }
    }

    /// The primitives photon tracing must build: the estimator's own, plus what it
    /// cannot carry: beams (and for volumes planes) on segments leaving a surface or light.
    pub fn needs(self) -> Needs {
        let mut n = Needs::default();
        match self {
            Estimator::Pt => {}
            Estimator::Pp3d | Estimator::Pb2d | Estimator::Pb3d => n.points = true,
            Estimator::Bb1d => n.beams = Coverage::All,
            Estimator::Qb0d | Estimator::Qb1d => {
                n.planes = Coverage::All;
                n.beams = Coverage::FromSurfaces;
            }
            Estimator::Vp0d | Estimator::Vb => {
                n.volumes = true;
                n.planes = Coverage::FromSurfaces;
                n.beams = Coverage::FromSurfaces;
            }
        }
        n
    }
}

/// The settings of a render.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// Which estimator renders the volume component.
    pub estimator: Estimator,
    /// Photon paths per pass.
    pub photons: u64,
    /// Blur radius of the first pass (world units).
    pub radius: f64,
    /// Progressive radius reduction `α` (Knaus & Zwicker 2011); 1 keeps the radius.
    pub alpha: f64,
    /// Control variate for chord integrals (`qb1d`, `vb`).
    pub control_variate: bool,
    /// Medium-scattering orders to keep.
    pub orders: Orders,
    /// Only the volume component.
    pub volume_only: bool,
    /// Seed.
    pub seed: u64,
    /// Kernel shape for the blurred estimators.
    pub kernel: Kernel,
    /// Path length limit.
    pub max_depth: u32,
}

impl Settings {
    /// The blur radius in pass `k` (0-based): `r_k^d = r_0^d Π_{j<k} (j + 1 + α − 1)/(j + 1)`,
    /// the progressive photon mapping sequence for blur dimension `d`.
    pub fn radius_at(&self, pass: u64) -> f64 {
        let d = self.estimator.blur_dimension();
        if d == 0 || self.alpha >= 1.0 {
            return self.radius;
        }
        let mut ratio = 1.0f64;
        for j in 1..=pass {
            ratio *= (j as f64 - 1.0 + self.alpha + 1.0) / (j as f64 + 1.0);
        }
        self.radius * ratio.powf(1.0 / d as f64)
    }
}

/// One pass's image and counters.
#[derive(Clone, Debug)]
pub struct PassImage {
    /// Linear RGB, row-major; black where the pass was stopped before the pixel.
    pub image: Vec<DVec3>,
    /// The pass's counters.
    pub stats: PassStats,
    /// Pixels rendered: all of them unless the stop flag was raised during the pass.
    pub rendered: usize,
}

impl PassImage {
    /// Whether every pixel was rendered.
    pub fn is_complete(&self) -> bool {
        self.rendered == self.image.len()
    }
}

/// Counters of one pass.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct PassStats {
    /// From photon tracing.
    pub trace: TraceStats,
    /// Camera segments queried.
    pub segments: u64,
    /// Primitive–segment kernel evaluations.
    pub evaluations: u64,
    /// Those that contributed light: a value above 0 (so not a miss, an occluded
    /// sample or a point outside the kernel). Each of them formed a phase function
    /// value.
    pub contributions: u64,
    /// Shadow rays traced for plane and volume samples.
    pub shadow_rays: u64,
    /// Visibility queries answered without a ray (primitive touching no geometry).
    pub shadow_rays_skipped: u64,
    /// Primitives built, by kind: points, beams, planes, volumes.
    pub primitives: [u64; 4],
    /// Primitive kinds whose camera grid would have exceeded
    /// [`MAX_GRID_ENTRIES`](crate::query::MAX_GRID_ENTRIES), so that their camera rays
    /// queried the BVH instead (slower, the same estimate).
    pub grids_over_cap: u64,
    /// Seconds spent tracing photons and storing the primitives (a primitive BVH is
    /// built by the first query that needs it, in `render_seconds`).
    pub build_seconds: f64,
    /// Seconds spent rendering.
    pub render_seconds: f64,
}

/// The photon primitives of a pass with their BVHs.
pub struct Primitives {
    points: PrimitiveIndex<Stored<photon_kernels::estimator::PhotonPoint>>,
    beams: PrimitiveIndex<Stored<photon_kernels::estimator::PhotonBeam>>,
    /// Planes (kernel weight: the grey part of the power), and their groups and
    /// blockers (the store without its planes).
    planes: PrimitiveIndex<crate::photon::Plane>,
    plane_info: PlaneStore,
    volumes: PrimitiveIndex<Stored<photon_kernels::estimator::PhotonVolume>>,
    /// Tracing statistics.
    pub stats: TraceStats,
}

impl Primitives {
    /// Traces photons and indexes what the estimator needs, with boxes for radius `r`.
    pub fn build(scene: &Scene, settings: &Settings, pass: u64, r: f64) -> Self {
        let trace = TraceSettings {
            paths: settings.photons,
            needs: settings.estimator.needs(),
            orders: settings.orders,
            seed: settings.seed,
            pass,
            max_depth: settings.max_depth,
        };
        let mut map: PhotonMap = photon::trace(scene, &trace);
        let planes = std::mem::take(&mut map.planes.planes);
        let pad = |(lo, hi): (DVec3, DVec3), r: f64| (lo - DVec3::splat(r), hi + DVec3::splat(r));
        let planes_r = if settings.estimator == Estimator::Qb1d {
            r
        } else {
            0.0
        };
        Self {
            points: PrimitiveIndex::build(map.points, |p| {
                pad((p.prim.position(), p.prim.position()), r)
            }),
            beams: PrimitiveIndex::build(map.beams, |b| {
                let (b, e) = (&b.prim, b.prim.edge());
                pad(
                    photon::bounds(&[b.origin(), b.origin() + e.dir * e.length]),
                    r,
                )
            }),
            planes: PrimitiveIndex::build(planes, |q| {
                pad(photon::bounds(&q.frame().corners()), planes_r)
            }),
            plane_info: map.planes,
            volumes: PrimitiveIndex::build(map.volumes, |v| {
                photon::bounds(&v.prim.frame().corners())
            }),
            stats: map.stats,
        }
    }

    /// Builds the camera-ray candidates by image tile of every kind (for
    /// [`Pass::render`]); supports as in [`Primitives::build`], blur radius `r`. Returns
    /// how many kinds' grids were over their cap (those query the BVH).
    fn prepare_camera_grids(&self, proj: &Projection, r: f64, planes_r: f64) -> u64 {
        let c = proj.position();
        // Cubes of half-width h around the ends contain the balls of radius r: the hull
        // of a beam's (a point's) cubes contains its support, whose distance from the
        // camera is at least the axis's less h √3.
        let h = r * (1.0 + 1e-9);
        let cube = |p: DVec3| -> [DVec3; 8] {
            std::array::from_fn(|k| {
                let s = |bit: usize| if (k >> bit) & 1 == 1 { h } else { -h };
                p + DVec3::new(s(0), s(1), s(2))
            })
        };
        let reach = h * 3f64.sqrt() * (1.0 + 1e-9);
        let points = self.points.prepare_camera_grid(proj, |p| {
            let x = p.prim.position();
            (cube(x).to_vec(), (c - x).length() - reach)
        });
        let beams = self.beams.prepare_camera_grid(proj, |b| {
            let (b, e) = (&b.prim, b.prim.edge());
            let (p0, d) = (b.origin(), e.dir * e.length);
            let t = ((c - p0).dot(d) / d.length_squared()).clamp(0.0, 1.0);
            let near = if t.is_finite() {
                (c - (p0 + d * t)).length() - reach
            } else {
                0.0
            };
            let mut v = cube(p0).to_vec();
            v.extend(cube(p0 + d));
            (v, near)
        });
        let hp = planes_r * (1.0 + 1e-9);
        let planes = self.planes.prepare_camera_grid(proj, |q| {
            let (f, p) = (q.frame(), q.frame().origin());
            let n = f.normal() * hp;
            let mut v = Vec::with_capacity(8);
            for corner in f.corners() {
                v.push(corner + n);
                v.push(corner - n);
            }
            // The slab lies within hp of the plane through p (relative rounding of the
            // unit normal aside, which the 1e-9 relative slack covers).
            let gap = (c - p).dot(f.normal()).abs();
            let near = gap - hp - 1e-9 * (gap + (c - p).length());
            (v, near)
        });
        let volumes = self
            .volumes
            .prepare_camera_grid(proj, |v| (v.prim.frame().corners().to_vec(), 0.0));
        [points, beams, planes, volumes]
            .iter()
            .filter(|&&built| !built)
            .count() as u64
    }

    /// Counts by kind: points, beams, planes, volumes.
    pub fn counts(&self) -> [u64; 4] {
        [
            self.points.len(),
            self.beams.len(),
            self.planes.len(),
            self.volumes.len(),
        ]
        .map(|n| n as u64)
    }
}

/// One pass: the photon primitives traced for it (none for `pt`), its blur radius,
/// and its counters. Everything a camera ray needs.
pub struct Pass<'a> {
    scene: &'a Scene,
    settings: Settings,
    prims: Option<Primitives>,
    r: f64,
    index: u64,
    counters: Counters,
    build_seconds: f64,
}

impl<'a> Pass<'a> {
    /// Traces the photons of pass `index` and builds their BVHs.
    pub fn new(scene: &'a Scene, settings: &Settings, index: u64) -> Self {
        let r = settings.radius_at(index);
        let t0 = std::time::Instant::now();
        let prims = (settings.estimator != Estimator::Pt)
            .then(|| Primitives::build(scene, settings, index, r));
        Self {
            scene,
            settings: *settings,
            prims,
            r,
            index,
            counters: Counters::default(),
            build_seconds: t0.elapsed().as_secs_f64(),
        }
    }

    /// The blur radius of this pass.
    pub fn radius(&self) -> f64 {
        self.r
    }

    /// Primitives by kind: points, beams, planes, volumes.
    pub fn primitive_counts(&self) -> [u64; 4] {
        self.prims.as_ref().map_or([0; 4], Primitives::counts)
    }

    /// The radiance arriving at `origin` from direction `−dir`, one sample; `inside`
    /// says whether `origin` is in the medium.
    pub fn radiance(&self, origin: DVec3, dir: DVec3, inside: bool, rng: &mut Rng) -> DVec3 {
        let mut intervals = Vec::new();
        pixel(
            self.scene,
            &self.settings,
            self.prims.as_ref(),
            self.r,
            origin,
            dir,
            inside,
            rng,
            &mut intervals,
            &self.counters,
        )
    }

    /// Renders the image (linear RGB, row-major, one jittered sample per pixel, tiles or
    /// rows in parallel). Where `stop` is raised during the pass, the tiles (or rows)
    /// already begun are finished and the rest stay black: [`PassImage::rendered`]
    /// counts the pixels rendered.
    pub fn render(&self, stop: &AtomicBool) -> PassImage {
        let t1 = std::time::Instant::now();
        let (scene, settings) = (self.scene, &self.settings);
        let cam = scene.camera;
        let camera_inside = scene.in_medium(cam.position);
        // Camera rays query the primitives of their image tile instead of the BVHs.
        let (grids, grids_over_cap) = match (&self.prims, Projection::new(&cam)) {
            (Some(prims), Some(proj)) => {
                let planes_r = if settings.estimator == Estimator::Qb1d {
                    self.r
                } else {
                    0.0
                };
                (true, prims.prepare_camera_grids(&proj, self.r, planes_r))
            }
            _ => (false, 0),
        };
        let (image, rendered) = match (grids, scene.medium) {
            (true, Some(m)) => self.render_tiles(&m, camera_inside, stop),
            _ => self.render_rows(camera_inside, stop),
        };
        let mut stats = self.stats();
        stats.grids_over_cap = grids_over_cap;
        stats.render_seconds = t1.elapsed().as_secs_f64();
        PassImage {
            image,
            stats,
            rendered,
        }
    }

    /// The image row by row, each pixel on its own (`pt`, a scene without a medium, or
    /// a camera without a projection): its primitives, if any, through the BVHs.
    fn render_rows(&self, camera_inside: bool, stop: &AtomicBool) -> (Vec<DVec3>, usize) {
        let (scene, settings) = (self.scene, &self.settings);
        let cam = scene.camera;
        let (w, h) = (cam.width as usize, cam.height as usize);
        let rows: Vec<Option<Vec<DVec3>>> = (0..h)
            .into_par_iter()
            .map(|y| {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                let mut row = Vec::with_capacity(w);
                let mut intervals = Vec::new();
                for x in 0..w {
                    let mut rng = self.pixel_rng(x, y);
                    let [jx, jy] = rng.pair();
                    let dir = cam.direction(x as f64 + jx, y as f64 + jy);
                    row.push(pixel(
                        scene,
                        settings,
                        self.prims.as_ref(),
                        self.r,
                        cam.position,
                        dir,
                        camera_inside,
                        &mut rng,
                        &mut intervals,
                        &self.counters,
                    ));
                }
                Some(row)
            })
            .collect();
        let mut image = Vec::with_capacity(w * h);
        let mut rendered = 0;
        for row in rows {
            match row {
                Some(row) => {
                    rendered += row.len();
                    image.extend(row);
                }
                None => image.resize(image.len() + w, DVec3::ZERO),
            }
        }
        (image, rendered)
    }

    /// The image tile by tile: the camera segments of a tile's pixels are queried
    /// together, each candidate primitive of the tile against all of them in turn, so a
    /// primitive is read from memory once per tile instead of once per pixel. Every
    /// pixel draws from its own generator in the same order as alone, so the image does
    /// not depend on the thread count.
    fn render_tiles(
        &self,
        m: &crate::scene::Medium,
        camera_inside: bool,
        stop: &AtomicBool,
    ) -> (Vec<DVec3>, usize) {
        match m.hg() {
            Some(hg) => self.render_tiles_in(&Media::new(m, hg), camera_inside, stop),
            None => self.render_tiles_in(&Media::new(m, Isotropic), camera_inside, stop),
        }
    }

    fn render_tiles_in<P: Phase + Send + Sync>(
        &self,
        medium: &Media<P>,
        camera_inside: bool,
        stop: &AtomicBool,
    ) -> (Vec<DVec3>, usize) {
        let (scene, settings) = (self.scene, &self.settings);
        let cam = scene.camera;
        let (w, h) = (cam.width as usize, cam.height as usize);
        let tile = TILE as usize;
        let (tiles_x, tiles_y) = (w.div_ceil(tile), h.div_ceil(tile));
        // Each plane's view of the camera, once for the pass, where the camera rays'
        // segments start at the camera (in the medium), and up to MAX_VIEWS planes
        // (152 B each); beyond, each tile entry forms its own.
        let views: Vec<PlaneView<'_, ShortEdges>> = match &self.prims {
            Some(prims)
                if settings.estimator == Estimator::Qb1d
                    && camera_inside
                    && prims.planes.len() <= MAX_VIEWS =>
            {
                prims
                    .planes
                    .items
                    .par_iter()
                    .map(|q| q.view_from(cam.position, self.r))
                    .collect()
            }
            _ => Vec::new(),
        };
        let tiles: Vec<Option<Vec<(usize, DVec3)>>> = (0..tiles_x * tiles_y)
            .into_par_iter()
            .map(|t| {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                let (tx, ty) = (t % tiles_x, t / tiles_x);
                let mut batch = Batch::default();
                let mut intervals = Vec::new();
                let mut rngs = Vec::with_capacity(tile * tile);
                let mut rays = Vec::with_capacity(tile * tile);
                let mut index = Vec::with_capacity(tile * tile);
                // The segments of each pixel of the tile, by its bit (none for pixels
                // beyond the image).
                let mut pixels = [(0u32, 0u32); TILE_PIXELS];
                for y in ty * tile..((ty + 1) * tile).min(h) {
                    for x in tx * tile..((tx + 1) * tile).min(w) {
                        let mut rng = self.pixel_rng(x, y);
                        let [jx, jy] = rng.pair();
                        let dir = cam.direction(x as f64 + jx, y as f64 + jy);
                        let ray = CameraRay::new(
                            scene,
                            medium,
                            cam.position,
                            dir,
                            camera_inside,
                            &mut intervals,
                            &mut batch,
                            rngs.len(),
                        );
                        pixels[pixel_bit(x, y)] = (ray.segs.start as u32, ray.segs.end as u32);
                        rngs.push(rng);
                        rays.push(ray);
                        index.push(y * w + x);
                    }
                }
                let mut out = vec![DVec3::ZERO; batch.segs.len()];
                volume(
                    scene,
                    settings,
                    medium,
                    self.prims.as_ref(),
                    self.r,
                    &batch,
                    &mut rngs,
                    &mut out,
                    &self.counters,
                    Some((t as u32, &pixels)),
                    &views,
                );
                let pixels = rays
                    .iter()
                    .zip(&mut rngs)
                    .zip(index)
                    .map(|((ray, rng), i)| {
                        (i, ray.finish(scene, settings, medium, &batch, &out, rng))
                    })
                    .collect();
                Some(pixels)
            })
            .collect();
        let mut image = vec![DVec3::ZERO; w * h];
        let mut rendered = 0;
        for tile in tiles.into_iter().flatten() {
            rendered += tile.len();
            for (i, l) in tile {
                image[i] = l;
            }
        }
        (image, rendered)
    }

    /// The generator of pixel `(x, y)` in this pass.
    fn pixel_rng(&self, x: usize, y: usize) -> Rng {
        let w = self.scene.camera.width as usize;
        Rng::new(
            self.settings.seed,
            camera_stream(self.index),
            (y * w + x) as u64,
        )
    }

    /// The counters so far.
    pub fn stats(&self) -> PassStats {
        let mut stats = self.counters.stats();
        if let Some(p) = &self.prims {
            stats.trace = p.stats;
            stats.primitives = p.counts();
        }
        stats.build_seconds = self.build_seconds;
        stats
    }
}

#[derive(Default)]
struct Counters {
    segments: AtomicU64,
    evaluations: AtomicU64,
    contributions: AtomicU64,
    shadow_rays: AtomicU64,
    skipped: AtomicU64,
}

impl Counters {
    fn stats(&self) -> PassStats {
        PassStats {
            segments: self.segments.load(Ordering::Relaxed),
            evaluations: self.evaluations.load(Ordering::Relaxed),
            contributions: self.contributions.load(Ordering::Relaxed),
            shadow_rays: self.shadow_rays.load(Ordering::Relaxed),
            shadow_rays_skipped: self.skipped.load(Ordering::Relaxed),
            ..PassStats::default()
        }
    }
}

/// The camera ray's radiance: volume component by the estimator, surface component by
/// path tracing from the first surface.
#[allow(clippy::too_many_arguments)]
fn pixel(
    scene: &Scene,
    settings: &Settings,
    prims: Option<&Primitives>,
    r: f64,
    origin: DVec3,
    dir: DVec3,
    inside: bool,
    rng: &mut Rng,
    intervals: &mut Vec<(f64, f64)>,
    counters: &Counters,
) -> DVec3 {
    let Some(m) = scene.medium else {
        return if settings.volume_only {
            DVec3::ZERO
        } else {
            surface(
                scene,
                settings,
                &Media::vacuum(),
                origin,
                dir,
                DVec3::ONE,
                None,
                rng,
            )
        };
    };
    // The one dispatch on the phase function: everything below is generic over it.
    let args = (prims, r, origin, dir, inside);
    match m.hg() {
        Some(hg) => pixel_in(
            scene,
            settings,
            &Media::new(&m, hg),
            args,
            rng,
            intervals,
            counters,
        ),
        None => pixel_in(
            scene,
            settings,
            &Media::new(&m, Isotropic),
            args,
            rng,
            intervals,
            counters,
        ),
    }
}

/// The kernels' media of the scene's medium, one per colour channel (the three equal in
/// a grey medium).
///
/// A chromatic medium is rendered one channel per path: photon paths as
/// [`photon::path_channel`] says, and each primitive is evaluated with its own
/// channel's medium; a path traced from the camera (`pt`, and every estimator's surface
/// component) carries a channel drawn uniformly, its throughput 3 in that channel and 0
/// in the others ([`Media::camera_path`]). What the camera ray itself does is done in
/// all channels at once: its transmittance per channel, and for `pp3d` and `vp0d` one
/// camera distance per segment ([`Media::sample_camera`]) from the balance-heuristic
/// mixture of the channels' `Tr_c / ∫Tr_c`, whose weight `Tr_c(s) / p(s)` is at most
/// `3 ∫Tr_c` in every channel however different their extinctions. In a grey medium no
/// random number is drawn and nothing is re-weighted: the images are those of a
/// one-channel renderer.
struct Media<P: Phase> {
    channels: [KMedium<P>; 3],
    grey: bool,
    /// The least `σ_t` of the channels (the camera ray's reach).
    sigma_least: f64,
}

impl<P: Phase> Media<P> {
    /// The media of the scene's (validated) medium.
    fn new(m: &crate::scene::Medium, phase: P) -> Self {
        let channels = std::array::from_fn(|c| {
            KMedium::new(m.sigma_s[c], m.sigma_a[c], phase).expect("validated when loading")
        });
        Self {
            channels,
            grey: m.is_grey(),
            sigma_least: m.sigma_t().min_element(),
        }
    }

    /// Channel `c`'s medium.
    #[inline]
    fn of(&self, c: u8) -> &KMedium<P> {
        &self.channels[usize::from(c)]
    }

    /// The camera transmittance over a distance `t`, per channel.
    fn transmittance(&self, t: f64) -> DVec3 {
        DVec3::from_array(self.channels.map(|m| {
            transmittance(m.sigma_t(), t).expect("a validated medium over a finite distance")
        }))
    }

    /// A camera distance on `[0, s_max)` and its weight `Tr_c(s) / p(s)` per channel,
    /// from one uniform number. Grey: `s ∝ Tr`, weight `∫Tr`. Chromatic: the channel
    /// `j = ⌊3u⌋` (the rest of `3u` its uniform number) samples `s ∝ Tr_j`, so `p` is
    /// the mixture `(1/3) Σ_j Tr_j / ∫Tr_j` and each weight is at most `3 ∫Tr_c`.
    /// `None` where a chord integral is not finite, or in the ~1e-300 chance that the
    /// sampled channel's own `Tr` underflows at `s` (an unbiasedness loss of that
    /// order).
    fn sample_camera(&self, s_max: f64, u: f64) -> Option<(f64, DVec3)> {
        if self.grey {
            let (s, weight) = sample_chord(self.channels[0].sigma_t(), 0.0, s_max, u)?;
            return Some((s, DVec3::splat(weight)));
        }
        let j = pick_channel(u);
        // 3u − j is exact (Sterbenz) and below 1 for u < 1.
        let (s, _) = sample_chord(self.channels[j].sigma_t(), 0.0, s_max, u * 3.0 - j as f64)?;
        let tr = self.transmittance(s);
        let mut mixture = 0.0;
        for (c, m) in self.channels.iter().enumerate() {
            mixture += tr[c] / chord_integral(m.sigma_t(), 0.0, s_max)? / 3.0;
        }
        (mixture > 0.0).then(|| (s, tr / mixture))
    }

    /// The medium a path from the camera is traced in and its starting throughput:
    /// in a grey medium the medium and 1 in every channel (no random number drawn);
    /// else a channel drawn uniformly from `rng`, its medium, and 3 in that channel.
    fn camera_path(&self, rng: &mut Rng) -> (&KMedium<P>, DVec3) {
        if self.grey {
            return (&self.channels[0], DVec3::ONE);
        }
        let c = pick_channel(rng.uniform());
        (
            &self.channels[c],
            crate::scene::only_channel(DVec3::ONE, c, 3.0),
        )
    }
}

/// The channel `⌊3u⌋` of a uniform number `u ∈ [0, 1)` (2 should rounding reach 3).
fn pick_channel(u: f64) -> usize {
    ((u * 3.0) as usize).min(2)
}

impl Media<Isotropic> {
    /// No medium.
    fn vacuum() -> Self {
        let vacuum = KMedium::new(0.0, 0.0, Isotropic).expect("vacuum");
        Self {
            channels: [vacuum; 3],
            grey: true,
            sigma_least: 0.0,
        }
    }
}

/// [`pixel`] in a medium with the phase function `P`; `args` are `pixel`'s `(prims, r,
/// origin, dir, inside)`. The ray's segments query the primitives through the BVHs.
#[allow(clippy::too_many_arguments)]
fn pixel_in<P: Phase + Send + Sync>(
    scene: &Scene,
    settings: &Settings,
    medium: &Media<P>,
    (prims, r, origin, dir, inside): (Option<&Primitives>, f64, DVec3, DVec3, bool),
    rng: &mut Rng,
    intervals: &mut Vec<(f64, f64)>,
    counters: &Counters,
) -> DVec3 {
    let mut batch = Batch::default();
    let ray = CameraRay::new(scene, medium, origin, dir, inside, intervals, &mut batch, 0);
    let mut out = vec![DVec3::ZERO; batch.segs.len()];
    volume(
        scene,
        settings,
        medium,
        prims,
        r,
        &batch,
        std::slice::from_mut(rng),
        &mut out,
        counters,
        None,
        &[],
    );
    ray.finish(scene, settings, medium, &batch, &out, rng)
}

/// The camera side of a pixel: its ray, where its medium segments are in a [`Batch`],
/// the transmittance through all of them, and the first surface.
struct CameraRay {
    origin: DVec3,
    dir: DVec3,
    /// The indices of this ray's segments in the batch.
    segs: std::ops::Range<usize>,
    /// The camera transmittance to the first surface, per channel.
    tr: DVec3,
    hit: Option<crate::transport::SurfaceHit>,
}

impl CameraRay {
    /// The ray's medium intervals, appended to `batch` as segments of pixel `pixel`
    /// (with the transmittance before each).
    #[allow(clippy::too_many_arguments)]
    fn new<P: Phase>(
        scene: &Scene,
        medium: &Media<P>,
        origin: DVec3,
        dir: DVec3,
        inside: bool,
        intervals: &mut Vec<(f64, f64)>,
        batch: &mut Batch,
        pixel: usize,
    ) -> Self {
        let sigma_t = medium.sigma_least;
        // Beyond 50 optical depths (of the least extinct channel) the camera
        // transmittance is below 2e-22.
        let t_max = if sigma_t > 0.0 { 50.0 / sigma_t } else { 1e30 };
        let t_max = scene.clip_distance.map_or(t_max, |d| d.min(t_max));
        let hit = scene.medium_intervals(origin, dir, t_max, inside, None, intervals);
        let first = batch.segs.len();
        let mut tr = DVec3::ONE;
        for &(s0, s1) in intervals.iter() {
            // The camera's own point where the interval starts there: `o + d · 0` is not
            // `o` bit for bit for a coordinate of −0.0, and the planes' views of the
            // camera serve only segments that start exactly at it.
            let start = if s0 == 0.0 { origin } else { origin + dir * s0 };
            if let Some(seg) = Segment::new(start, dir, 0.0, s1 - s0) {
                batch.segs.push(seg);
                batch.pixel.push(pixel);
                batch.tr_before.push(tr);
            }
            tr *= medium.transmittance(s1 - s0);
        }
        Self {
            origin,
            dir,
            segs: first..batch.segs.len(),
            tr,
            hit,
        }
    }

    /// The pixel's radiance: the volume radiance `out` of its segments, each through
    /// the transmittance before it, and the surface component.
    fn finish<P: Phase>(
        &self,
        scene: &Scene,
        settings: &Settings,
        medium: &Media<P>,
        batch: &Batch,
        out: &[DVec3],
        rng: &mut Rng,
    ) -> DVec3 {
        let mut l = DVec3::ZERO;
        for k in self.segs.clone() {
            l += out[k] * batch.tr_before[k];
        }
        if !settings.volume_only
            && let Some(h) = self.hit
        {
            l += surface(
                scene,
                settings,
                medium,
                self.origin,
                self.dir,
                self.tr,
                Some(h),
                rng,
            );
        }
        l
    }
}

/// The most planes whose camera views a pass forms up front (about 2.5 GiB of views).
const MAX_VIEWS: usize = 1 << 24;

/// Medium segments of camera rays queried together, and the pixel (index into the
/// batch's random-number generators) each belongs to.
#[derive(Default)]
struct Batch {
    segs: Vec<Segment>,
    pixel: Vec<usize>,
    /// The camera transmittance before each segment, per channel.
    tr_before: Vec<DVec3>,
}

/// The volume component along each segment of `batch` into `out` (the segments of
/// one image tile, or one ray's): `rngs[batch.pixel[k]]` draws segment `k`'s numbers.
/// `views` holds each plane's view of the camera for `qb1d`, formed once per pass
/// (empty: formed per candidate, from the origin of the batch's first segment — once per
/// tile entry, or per segment and candidate without a tile).
#[allow(clippy::too_many_arguments)]
fn volume<P: Phase + Send + Sync>(
    scene: &Scene,
    settings: &Settings,
    media: &Media<P>,
    prims: Option<&Primitives>,
    r: f64,
    batch: &Batch,
    rngs: &mut [Rng],
    out: &mut [DVec3],
    counters: &Counters,
    tile: Option<(u32, &[(u32, u32); TILE_PIXELS])>,
    views: &[PlaneView<'_, ShortEdges>],
) {
    let segs = &batch.segs[..];
    counters
        .segments
        .fetch_add(segs.len() as u64, Ordering::Relaxed);
    let Some(prims) = prims else {
        for (k, seg) in segs.iter().enumerate() {
            out[k] = pt_volume(scene, settings, media, seg, &mut rngs[batch.pixel[k]]);
        }
        return;
    };
    let (mut evals, mut hits) = (0u64, 0u64);
    let mut rays = 0u64;
    let mut skipped = 0u64;
    let sampling = if settings.control_variate {
        ChordSampling::ControlVariate
    } else {
        ChordSampling::Naive
    };
    let kernel = settings.kernel;
    // Beams: all of bb1d, or single scattering for planes and volumes.
    prims.beams.for_each_candidate_batch(tile, segs, |_, b, k| {
        evals += 1;
        if let Some(c) = bb1d(media.of(b.channel), &b.prim, &segs[k], kernel, r) {
            gather(&mut out[k], &mut hits, b.power(), c.value);
        }
    });
    match settings.estimator {
        Estimator::Pp3d => {
            for (k, seg) in segs.iter().enumerate() {
                let u = rngs[batch.pixel[k]].uniform();
                if let Some((s, weights)) = media.sample_camera(seg.s_max(), u) {
                    prims.points.for_each_at_point(seg.at(s), |_, p| {
                        evals += 1;
                        let camera = (s, weights[usize::from(p.channel)]);
                        let medium = media.of(p.channel);
                        if let Some(c) = pp3d(medium, &p.prim, seg, camera, kernel, r) {
                            gather(&mut out[k], &mut hits, p.power(), c.value);
                        }
                    });
                }
            }
        }
        Estimator::Pb2d | Estimator::Pb3d => {
            let is_2d = settings.estimator == Estimator::Pb2d;
            prims
                .points
                .for_each_candidate_batch(tile, segs, |_, p, k| {
                    evals += 1;
                    let medium = media.of(p.channel);
                    let c = if is_2d {
                        pb2d(medium, &p.prim, &segs[k], kernel, r)
                    } else {
                        pb3d(medium, &p.prim, &segs[k], r)
                    };
                    if let Some(c) = c {
                        gather(&mut out[k], &mut hits, p.power(), c.value);
                    }
                });
        }
        _ => {}
    }
    // Planes: qb0d / qb1d, and order 2 (qb0d) for the volume estimators.
    if !prims.planes.is_empty() {
        let blurred = settings.estimator == Estimator::Qb1d;
        let info = &prims.plane_info;
        // Per tile entry, each plane's view of the camera (for qb1d), colour and
        // shadow test are looked up once. The view serves the segments that start at
        // the camera (all of them when the camera is in an unbounded medium); others,
        // such as a ray's later medium intervals, get `slab_chord`'s chord from it
        // instead.
        let camera = segs.first().map_or(DVec3::ZERO, |s| s.origin());
        prims.planes.for_each_candidate_prepared(
            tile,
            segs,
            |i, q| {
                let view = match views.get(i as usize) {
                    Some(&view) => Some(view),
                    None => blurred.then(|| q.view_from(camera, r)),
                };
                let shadows = info.shadow_test(i, q);
                let group = info.group(i);
                (view, group.chroma, media.of(group.channel), shadows)
            },
            |_, q, (view, chroma, medium, shadows), k| {
                evals += 1;
                let visible = shadow_test(scene, shadows, &mut rays, &mut skipped);
                let c = match view {
                    Some(view) => {
                        let u = [rngs[batch.pixel[k]].uniform()];
                        qb1d_from(*medium, view, &segs[k], &u, sampling, visible)
                    }
                    None => qb0d(*medium, q, &segs[k], visible),
                };
                // The kernel weight is the grey part of the power, the group's chroma the rest.
                if let Some(c) = c {
                    gather(&mut out[k], &mut hits, *chroma, c.value);
                }
            },
        );
    }
    match settings.estimator {
        Estimator::Vb => prims
            .volumes
            .for_each_candidate_batch(tile, segs, |_, v, k| {
                evals += 1;
                let shadows = ShadowTest::Blockers(volume_blockers(v));
                let visible = shadow_test(scene, &shadows, &mut rays, &mut skipped);
                let u = [rngs[batch.pixel[k]].uniform()];
                let medium = media.of(v.channel);
                if let Some(c) = vb(medium, &v.prim, &segs[k], &u, sampling, visible) {
                    gather(&mut out[k], &mut hits, v.power(), c.value);
                }
            }),
        Estimator::Vp0d => {
            for (k, seg) in segs.iter().enumerate() {
                let u = rngs[batch.pixel[k]].uniform();
                if let Some((s, weights)) = media.sample_camera(seg.s_max(), u) {
                    prims.volumes.for_each_at_point(seg.at(s), |_, v| {
                        evals += 1;
                        let shadows = ShadowTest::Blockers(volume_blockers(v));
                        let visible = shadow_test(scene, &shadows, &mut rays, &mut skipped);
                        let camera = (s, weights[usize::from(v.channel)]);
                        let medium = media.of(v.channel);
                        if let Some(c) = vp0d(medium, &v.prim, seg, camera, visible) {
                            gather(&mut out[k], &mut hits, v.power(), c.value);
                        }
                    });
                }
            }
        }
        _ => {}
    }
    counters.evaluations.fetch_add(evals, Ordering::Relaxed);
    counters.contributions.fetch_add(hits, Ordering::Relaxed);
    counters.shadow_rays.fetch_add(rays, Ordering::Relaxed);
    counters.skipped.fetch_add(skipped, Ordering::Relaxed);
}

/// Adds a kernel contribution `value` of a primitive of power `power` to a segment's
/// radiance, counting it in `hits` where it carried light.
#[inline(always)]
fn gather(radiance: &mut DVec3, hits: &mut u64, power: DVec3, value: f64) {
    *hits += u64::from(value > 0.0);
    *radiance += power * value;
}

/// What can block a volume's shadow rays.
fn volume_blockers(v: &Stored<photon_kernels::estimator::PhotonVolume>) -> Blockers<'static> {
    if v.needs_visibility {
        Blockers::Scene
    } else {
        Blockers::None
    }
}

/// The visibility closure of a plane or volume sample ([`ShadowTest::visible`]: an
/// exact shadow ray through the BVH, against the only triangles that can block it (for
/// a plane, in its own coordinates), or none at all for a primitive whose bounds touch
/// no geometry), counting rays and skips.
fn shadow_test<'a>(
    scene: &'a Scene,
    shadows: &'a ShadowTest<'a>,
    rays: &'a mut u64,
    skipped: &'a mut u64,
) -> impl FnMut(DVec3, DVec3, f64) -> bool + 'a {
    move |p, d, dist| {
        // The ray's arguments are used on the first branch alone, so the compiler can
        // leave them unformed for a primitive that nothing can block.
        if shadows.any() {
            *rays += 1;
            shadows.visible(scene, p, d, dist)
        } else {
            *skipped += 1;
            true
        }
    }
}

/// `pt`'s volume component along a segment: a camera vertex `y(s)` sampled ∝ `Tr` on the
/// segment (weight `∫ Tr`), times `σ_s` and the path-traced in-scattered radiance.
fn pt_volume<P: Phase>(
    scene: &Scene,
    settings: &Settings,
    media: &Media<P>,
    seg: &Segment,
    rng: &mut Rng,
) -> DVec3 {
    let path = media.camera_path(rng);
    let medium = path.0;
    let Some((s, weight)) = sample_chord(medium.sigma_t(), 0.0, seg.s_max(), rng.uniform()) else {
        return DVec3::ZERO;
    };
    let y = seg.at(s);
    trace_from(
        scene,
        settings,
        path,
        Vertex::Medium,
        y,
        seg.dir(),
        1,
        true,
        rng,
    ) * (weight * medium.sigma_s())
}

/// The surface component: the first surface's emission and reflected radiance, times
/// the camera transmittance `tr` to it.
#[allow(clippy::too_many_arguments)]
fn surface<P: Phase>(
    scene: &Scene,
    settings: &Settings,
    media: &Media<P>,
    origin: DVec3,
    dir: DVec3,
    tr: DVec3,
    hit: Option<crate::transport::SurfaceHit>,
    rng: &mut Rng,
) -> DVec3 {
    let hit = match hit {
        Some(h) => h,
        None => match scene.first_hit(origin, dir, f64::INFINITY, None) {
            Some(h) => h,
            None => return DVec3::ZERO,
        },
    };
    if scene.is_boundary(hit.triangle) {
        return DVec3::ZERO;
    }
    let x = origin + dir * hit.t;
    let tri = &scene.triangles[hit.triangle as usize];
    let mut l = DVec3::ZERO;
    if settings.orders.contains(0) && tri.normal.dot(dir) < 0.0 {
        l += scene.materials[tri.material as usize].emission;
    }
    let inside = scene.in_medium(x);
    let reflected = trace_from(
        scene,
        settings,
        media.camera_path(rng),
        Vertex::Surface(hit.triangle),
        x,
        dir,
        0,
        inside,
        rng,
    );
    (l + reflected) * tr
}

/// A scattering vertex of a path traced from the camera.
#[derive(Clone, Copy)]
enum Vertex {
    /// In the medium.
    Medium,
    /// On a surface triangle.
    Surface(u32),
}

/// Volumetric path tracing from a scattering vertex `x` reached along `w_c` (the
/// direction of travel from the camera side), `m` medium vertices so far: next-event
/// estimation at every vertex, phase or cosine sampling to continue, free-flight
/// sampling between vertices (weight `σ_s/σ_t` per medium vertex), Russian roulette.
/// Counts only light whose medium-scattering order is in `settings.orders`. The path is
/// traced in the given medium with the given starting throughput
/// ([`Media::camera_path`]: 3 in one channel of a chromatic medium).
#[allow(clippy::too_many_arguments)]
fn trace_from<P: Phase>(
    scene: &Scene,
    settings: &Settings,
    (medium, mut throughput): (&KMedium<P>, DVec3),
    mut vertex: Vertex,
    mut x: DVec3,
    mut w_c: DVec3,
    mut m: u32,
    mut inside: bool,
    rng: &mut Rng,
) -> DVec3 {
    let (sigma_t, albedo_medium) = (medium.sigma_t(), medium.albedo());
    let mut l = DVec3::ZERO;
    for depth in 0..settings.max_depth {
        // Next-event estimation, then the next direction.
        let (wn, skip) = match vertex {
            Vertex::Medium => {
                if settings.orders.contains(m)
                    && let Some(ls) = sample_light(scene, x, rng)
                {
                    let tr = scene.shadow_transmittance(
                        sigma_t,
                        x,
                        ls.dir,
                        ls.dist,
                        inside,
                        [None, ls.triangle],
                    );
                    if tr > 0.0 {
                        let f = medium.phase().eval(ls.dir.dot(w_c)).unwrap_or(0.0);
                        // Area lights are also reached by phase sampling (below): the
                        // balance heuristic bounds what a vertex next to the light adds.
                        let w = ls.pdf.map_or(1.0, |pl| pl / (pl + f));
                        l += throughput * ls.weight * (tr * f * w);
                    }
                }
                let Some(wn) = medium.phase().sample(w_c, rng.pair()) else {
                    break;
                };
                (wn.normalize(), None)
            }
            Vertex::Surface(tri) => {
                let t = &scene.triangles[tri as usize];
                let albedo = scene.materials[t.material as usize].albedo;
                let n = if t.normal.dot(w_c) < 0.0 {
                    t.normal
                } else {
                    -t.normal
                };
                if settings.orders.contains(m)
                    && let Some(ls) = sample_light(scene, x, rng)
                {
                    let cos = n.dot(ls.dir);
                    if cos > 0.0 {
                        let tr = scene.shadow_transmittance(
                            sigma_t,
                            x,
                            ls.dir,
                            ls.dist,
                            inside,
                            [Some(tri), ls.triangle],
                        );
                        l += throughput
                            * albedo
                            * ls.weight
                            * (tr * cos * std::f64::consts::FRAC_1_PI);
                    }
                }
                if albedo == DVec3::ZERO {
                    break;
                }
                throughput *= albedo;
                (cosine_hemisphere(n, rng.pair()), Some(tri))
            }
        };
        if depth >= 3 {
            let q = throughput.max_element().min(1.0);
            if rng.uniform() >= q {
                break;
            }
            throughput /= q;
        }
        // Find the next vertex, passing medium boundaries.
        let from = (matches!(vertex, Vertex::Medium) && settings.orders.contains(m)).then_some(x);
        let mut skip = skip;
        let next = loop {
            let hit = scene.first_hit(x, wn, f64::INFINITY, skip);
            if inside && sigma_t > 0.0 {
                let ell = sample_free_flight(sigma_t, rng.uniform()).unwrap_or(f64::INFINITY);
                if hit.is_none_or(|h| ell < h.t) {
                    x += wn * ell;
                    break Some(Vertex::Medium);
                }
            }
            let Some(h) = hit else { break None };
            x += wn * h.t;
            skip = Some(h.triangle);
            if scene.is_boundary(h.triangle) {
                inside = !inside;
                continue;
            }
            break Some(Vertex::Surface(h.triangle));
        };
        // Phase sampling from a medium vertex that reached an area light: its share of
        // the balance heuristic with next-event estimation.
        if let (Some(p), Some(Vertex::Surface(tri))) = (from, next) {
            let t = &scene.triangles[tri as usize];
            let e = scene.materials[t.material as usize].emission;
            if e != DVec3::ZERO && t.normal.dot(wn) < 0.0 {
                let pp = medium.phase().eval(wn.dot(w_c)).unwrap_or(0.0);
                let pl = area_light_pdf(scene, p, tri, x);
                if pp > 0.0 {
                    l += throughput * e * (pp / (pp + pl));
                }
            }
        }
        match next {
            None => break,
            Some(Vertex::Medium) => {
                m += 1;
                if m > settings.orders.max {
                    break;
                }
                throughput *= albedo_medium;
            }
            Some(v) => vertex = v,
        }
        if let Some(Vertex::Medium) = next {
            vertex = Vertex::Medium;
        }
        w_c = wn;
    }
    l
}

/// The random stream of camera samples in pass `pass` (photon paths use the odd ones).
pub fn camera_stream(pass: u64) -> u64 {
    pass.wrapping_mul(2).wrapping_add(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The camera distance of a chromatic medium (`Media::sample_camera`): over
    /// stratified uniform numbers, each channel's mean weight is its `∫Tr`, and no
    /// weight exceeds `3 ∫Tr_c`, also with a channel that does not attenuate at all
    /// (where sampling with the least extinction had unbounded weights); `∫Tr` by hand,
    /// `(1 − e^{−σ_t s_max}) / σ_t` (`s_max` at `σ_t = 0`), not by the crate's
    /// `chord_integral`, which the mixture itself uses. Grey: the weight is
    /// `sample_chord`'s `∫Tr` itself in every channel, bit for bit.
    #[test]
    fn camera_distance_weights_are_unbiased_and_bounded() {
        // The mean over strata is a midpoint rule, not a random estimate: its error is
        // discretisation. Measured: ≤ 3.2e-10 on the first medium; 4.9e-7 on the
        // second, whose 40-long chord has a steep inverse CDF where a channel's density
        // is e^{−20} (3.5e-6 at 20000 strata: it falls as they grow, as discretisation
        // does and bias would not). A wrong mixture term or factor moves the mean by
        // percents.
        const REL: f64 = 2e-6;
        let n = 80_000;
        for (sigma_s, sigma_a, s_max) in [
            ([1.8, 0.6, 0.2], [0.2, 0.1, 0.2], 3.0),
            ([0.4, 0.15, 0.0], [0.1, 0.05, 0.0], 40.0),
            ([0.9; 3], [0.1; 3], 2.0),
        ] {
            let m = crate::scene::Medium {
                sigma_s: DVec3::from_array(sigma_s),
                sigma_a: DVec3::from_array(sigma_a),
                g: 0.0,
                bounded: false,
            };
            let media = Media::new(&m, Isotropic);
            let exact = m.sigma_t().to_array().map(|st: f64| {
                if st == 0.0 {
                    s_max
                } else {
                    -(-st * s_max).exp_m1() / st
                }
            });
            let mut mean = DVec3::ZERO;
            for i in 0..n {
                let u = (i as f64 + 0.5) / n as f64;
                let (s, w) = media.sample_camera(s_max, u).expect("a sample");
                assert!((0.0..s_max).contains(&s), "s = {s}");
                for c in 0..3 {
                    assert!(
                        w[c] <= 3.0 * exact[c] * (1.0 + 1e-12),
                        "{m:?}: w = {w} at u = {u}"
                    );
                }
                if m.is_grey() {
                    let grey = sample_chord(m.sigma_t().x, 0.0, s_max, u).unwrap().1;
                    assert_eq!(w, DVec3::splat(grey), "grey: the weight is sample_chord's");
                }
                mean += w / n as f64;
            }
            for c in 0..3 {
                assert!(
                    (mean[c] - exact[c]).abs() <= REL * exact[c],
                    "{m:?}: mean weight {mean} against ∫Tr {exact:?}"
                );
            }
        }
    }
}

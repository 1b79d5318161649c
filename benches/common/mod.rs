//! Shared set-up of the criterion benches: fixed-seed input batches, the `libm::exp`
//! baseline every group carries, and generators of primitives with camera segments
//! aimed at them (most of which hit, with the fraction counted and printed).
//!
//! Every bench times a pass over a pre-generated batch of [`BATCH`] inputs and reports
//! per-element throughput, so "time per element" is the cost of one call when calls
//! are independent (the out-of-order core may overlap neighbouring calls, as it does in
//! a renderer's loop over candidate primitives). Inputs and outputs go through
//! `std::hint::black_box`, so nothing is hoisted out of the loop or folded away.

// Each bench binary compiles this module and uses a different part of it.
#![allow(dead_code)]

use std::hint::black_box;

use std::cell::Cell;
use std::sync::Mutex;
use std::time::Instant;

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, Throughput};
use glam::DVec3;
use photon_kernels::geometry::Segment;
use photon_kernels::random::uniform;
use rand_pcg::Pcg64Mcg;

/// Inputs per timed pass: a few pages of data, streamed in order.
pub const BATCH: usize = 1024;

/// The seed of every input batch; `stream` separates the batches of one bench.
pub fn rng(stream: u64) -> Pcg64Mcg {
    Pcg64Mcg::new(0x5eed_f00d_cafe_u128 ^ (u128::from(stream) << 64))
}

/// Uniform in `[lo, hi)`.
pub fn uniform_in(rng: &mut Pcg64Mcg, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * uniform(rng)
}

/// A uniformly distributed unit vector (`z = 1 − 2u`, `φ = 2πu'`).
pub fn unit_vector(rng: &mut Pcg64Mcg) -> DVec3 {
    let z = 1.0 - 2.0 * uniform(rng);
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (std::f64::consts::TAU * uniform(rng)).sin_cos();
    DVec3::new(r * c, r * s, z)
}

/// A unit vector perpendicular to the unit `w`, uniformly distributed around it.
pub fn perpendicular(rng: &mut Pcg64Mcg, w: DVec3) -> DVec3 {
    let (t1, t2) = photon_kernels::geometry::orthonormal_basis(w);
    let (s, c) = (std::f64::consts::TAU * uniform(rng)).sin_cos();
    t1 * c + t2 * s
}

/// The baseline inputs: exponents `−σ_t s` with optical depths `σ_t s` uniform in
/// `[0, 4)`, the range the transmittances in the estimator batches see (`σ_t = 0.5`,
/// `s ∈ [0, 8)`). `libm::exp` branches on `|x|` at about 0.35 and 1.04, so the
/// distribution matters: depths uniform in `[0, 10)` take the same branch 90% of the
/// time and run faster than the ones the kernels meet.
pub fn exp_inputs(stream: u64) -> Vec<f64> {
    let mut r = rng(stream);
    (0..BATCH).map(|_| -4.0 * uniform(&mut r)).collect()
}

/// The baseline every group carries.
pub fn exp_baseline(x: &f64) -> f64 {
    libm::exp(*x)
}

/// One line of the summary printed at the end of a bench run.
#[derive(Clone, Debug)]
pub struct Line {
    pub group: String,
    pub id: String,
    /// The fraction of the batch that takes the full path, where it was counted.
    pub hits: Option<f64>,
    /// The fastest pass, ns per element.
    pub ns_min: f64,
    /// The median pass, ns per element.
    pub ns_median: f64,
    /// The median over rounds of (this pass) / (mean of the two `exp` passes around it).
    pub ratio: f64,
}

static SUMMARY: Mutex<Vec<Line>> = Mutex::new(Vec::new());
static HITS: Mutex<Vec<(String, f64)>> = Mutex::new(Vec::new());

/// The summary lines measured so far.
pub fn summary() -> Vec<Line> {
    SUMMARY.lock().unwrap().clone()
}

/// Whether this is a measuring run (`cargo bench` passes `--bench`); under
/// `cargo test --benches` criterion runs each bench once and the paired
/// measurement is skipped.
pub fn measuring() -> bool {
    std::env::args().any(|a| a == "--bench")
}

/// Rounds of the paired measurement (each: `exp`, kernel, `exp` over one batch).
const ROUNDS: usize = 301;

/// ns per element of one pass of `f` over `inputs`.
fn pass<T, R>(inputs: &[T], f: &impl Fn(&T) -> R) -> f64 {
    let start = Instant::now();
    for x in inputs {
        black_box(f(black_box(x)));
    }
    start.elapsed().as_secs_f64() * 1e9 / inputs.len() as f64
}

/// The paired measurement: the shared 2-core machine this runs on is loaded by other
/// jobs, which inflates criterion's means by a varying factor. Sandwiching each pass
/// of the kernel between two passes of the baseline (~50 µs each, well inside a time
/// slice) and taking the median of the per-round ratios cancels most of it; the
/// fastest pass estimates the cost on an unloaded core.
fn paired<T, R>(exp: &[f64], inputs: &[T], f: &impl Fn(&T) -> R) -> (f64, f64, f64) {
    for _ in 0..20 {
        pass(exp, &exp_baseline);
        pass(inputs, f);
    }
    let mut times = Vec::with_capacity(ROUNDS);
    let mut ratios = Vec::with_capacity(ROUNDS);
    for _ in 0..ROUNDS {
        let e0 = pass(exp, &exp_baseline);
        let k = pass(inputs, f);
        let e1 = pass(exp, &exp_baseline);
        times.push(k);
        ratios.push(k / (0.5 * (e0 + e1)));
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let min = times.iter().copied().fold(f64::INFINITY, f64::min);
    (min, median(&mut times), median(&mut ratios))
}

/// A criterion group with per-element throughput and the `libm::exp` baseline.
pub struct Group<'a> {
    group: BenchmarkGroup<'a, WallTime>,
    name: String,
    exp: Vec<f64>,
    /// The hit fraction of benches without a [`report_hits`] of their own id.
    default_hits: Option<f64>,
}

/// Starts `name` with its `exp (baseline)` bench; `stream` seeds the baseline inputs.
pub fn start_group<'a>(c: &'a mut Criterion, name: &str, stream: u64) -> Group<'a> {
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(BATCH as u64));
    let mut g = Group {
        group,
        name: name.to_owned(),
        exp: exp_inputs(stream),
        default_hits: None,
    };
    let xs = g.exp.clone();
    g.bench("exp (baseline)", &xs, exp_baseline);
    g
}

impl Group<'_> {
    /// Times one pass of `f` over `inputs`, every input and output through
    /// `black_box`; in a measuring run also the paired measurement, once.
    pub fn bench<T, R>(&mut self, id: &str, inputs: &[T], f: impl Fn(&T) -> R) {
        assert_eq!(inputs.len(), BATCH, "{id}: throughput assumes a full batch");
        let done = Cell::new(!measuring());
        let (exp, name, default_hits) = (&self.exp, &self.name, &self.default_hits);
        self.group.bench_function(id, |b| {
            if !done.replace(true) {
                let (ns_min, ns_median, ratio) = paired(exp, inputs, &f);
                let hits = HITS
                    .lock()
                    .unwrap()
                    .iter()
                    .find(|(h, _)| h == id)
                    .map(|&(_, f)| f)
                    .or(*default_hits);
                SUMMARY.lock().unwrap().push(Line {
                    group: name.clone(),
                    id: id.to_owned(),
                    hits,
                    ns_min,
                    ns_median,
                    ratio,
                });
            }
            b.iter(|| {
                for x in inputs {
                    black_box(f(black_box(x)));
                }
            });
        });
    }

    /// Reports the hit fraction of the benches that follow (their batches are built
    /// alike) under `id`, and uses it for those without their own.
    pub fn hits_for_following(&mut self, id: &str, hits: usize, total: usize) {
        report_hits(id, hits, total);
        self.default_hits = Some(hits as f64 / total as f64);
    }

    pub fn finish(self) {
        self.group.finish();
    }
}

/// Prints (to stdout) which fraction of a batch takes the full code path, and keeps it
/// for the summary line of the bench named `id`.
pub fn report_hits(id: &str, hits: usize, total: usize) {
    let f = hits as f64 / total as f64;
    println!("hit fraction {id}: {hits}/{total} = {f:.3}");
    HITS.lock().unwrap().push((id.to_owned(), f));
}

/// Prints the summary of a measuring run as a Markdown table.
pub fn print_summary() {
    let lines = summary();
    if lines.is_empty() {
        return;
    }
    println!();
    println!("| group | kernel | hit fraction | min ns/call | median ns/call | ratio to exp |");
    println!("|---|---|---|---|---|---|");
    for l in &lines {
        let hits = l.hits.map_or("1".to_owned(), |f| format!("{f:.3}"));
        println!(
            "| {} | {} | {hits} | {:.2} | {:.2} | {:.2} |",
            l.group, l.id, l.ns_min, l.ns_median, l.ratio
        );
    }
}

/// The end of a bench's `main`: the summary, then criterion's own.
pub fn finish() {
    print_summary();
    Criterion::default().configure_from_args().final_summary();
}

/// A camera segment through `target`: from `dist ∈ [1, 4)` before it along a random
/// direction, with `s ∈ [0, 2 dist]`, so the target sits mid-segment.
pub fn segment_through(rng: &mut Pcg64Mcg, target: DVec3) -> Segment {
    let dir = unit_vector(rng);
    let dist = uniform_in(rng, 1.0, 4.0);
    Segment::new(target - dir * dist, dir, 0.0, 2.0 * dist).expect("valid segment")
}

/// Two edge directions at least 0.2 rad apart in sine (realistic photon planes; the
/// near-degenerate ones cost the same and are the tests' business).
pub fn edge_pair(rng: &mut Pcg64Mcg) -> (DVec3, DVec3) {
    loop {
        let (a, b) = (unit_vector(rng), unit_vector(rng));
        if a.cross(b).length() > 0.2 {
            return (a, b);
        }
    }
}

/// Three edge directions with `|det| > 0.2`.
pub fn edge_triple(rng: &mut Pcg64Mcg) -> (DVec3, DVec3, DVec3) {
    loop {
        let (a, b, d) = (unit_vector(rng), unit_vector(rng), unit_vector(rng));
        if a.dot(b.cross(d)).abs() > 0.2 {
            return (a, b, d);
        }
    }
}

/// A photon plane's raw data and a camera segment aimed at it.
#[derive(Clone, Copy, Debug)]
pub struct PlaneCase {
    pub origin: DVec3,
    /// Unit directions and lengths of the edges.
    pub dirs: [DVec3; 2],
    pub lengths: [f64; 2],
    /// The slab half-width for blurred queries.
    pub r: f64,
    pub seg: Segment,
}

/// Planes of edges `[0.5, 2)` around the origin's cube `[−2, 2)³`, each with a segment
/// through the point `(α, β, h)`, `α, β ∈ [−margin, 1 + margin)`: through the plane
/// itself (`h = 0`) when `slab` is false, anywhere in the slab `|h| < r` when true,
/// `r ∈ [0.01, 0.1)`. With `margin = 0` every segment hits.
pub fn plane_cases(stream: u64, margin: f64, slab: bool) -> Vec<PlaneCase> {
    let mut r = rng(stream);
    (0..BATCH)
        .map(|_| {
            let origin = DVec3::new(
                uniform_in(&mut r, -2.0, 2.0),
                uniform_in(&mut r, -2.0, 2.0),
                uniform_in(&mut r, -2.0, 2.0),
            );
            let (wa, wb) = edge_pair(&mut r);
            let lengths = [uniform_in(&mut r, 0.5, 2.0), uniform_in(&mut r, 0.5, 2.0)];
            let radius = uniform_in(&mut r, 0.01, 0.1);
            let alpha = uniform_in(&mut r, -margin, 1.0 + margin);
            let beta = uniform_in(&mut r, -margin, 1.0 + margin);
            let h = if slab {
                uniform_in(&mut r, -radius, radius)
            } else {
                0.0
            };
            let normal = wa.cross(wb).normalize();
            let target = origin + wa * (alpha * lengths[0]) + wb * (beta * lengths[1]) + normal * h;
            PlaneCase {
                origin,
                dirs: [wa, wb],
                lengths,
                r: radius,
                seg: segment_through(&mut r, target),
            }
        })
        .collect()
}

/// A photon volume's raw data and a camera segment through it.
#[derive(Clone, Copy, Debug)]
pub struct VolumeCase {
    pub origin: DVec3,
    pub dirs: [DVec3; 3],
    pub lengths: [f64; 3],
    pub seg: Segment,
    /// The segment parameter of the target point.
    pub s_target: f64,
}

/// Parallelepipeds of edges `[0.5, 2)`, each with a segment through the point
/// `(α, β, γ) ∈ [−margin, 1 + margin)³`; `s_target` is that point's parameter.
pub fn volume_cases(stream: u64, margin: f64) -> Vec<VolumeCase> {
    let mut r = rng(stream);
    (0..BATCH)
        .map(|_| {
            let origin = DVec3::new(
                uniform_in(&mut r, -2.0, 2.0),
                uniform_in(&mut r, -2.0, 2.0),
                uniform_in(&mut r, -2.0, 2.0),
            );
            let (a, b, d) = edge_triple(&mut r);
            let lengths = [
                uniform_in(&mut r, 0.5, 2.0),
                uniform_in(&mut r, 0.5, 2.0),
                uniform_in(&mut r, 0.5, 2.0),
            ];
            let c: [f64; 3] = std::array::from_fn(|_| uniform_in(&mut r, -margin, 1.0 + margin));
            let target = origin
                + a * (c[0] * lengths[0])
                + b * (c[1] * lengths[1])
                + d * (c[2] * lengths[2]);
            let seg = segment_through(&mut r, target);
            VolumeCase {
                origin,
                dirs: [a, b, d],
                lengths,
                s_target: seg.project(target),
                seg,
            }
        })
        .collect()
}

/// A beam (or a photon point, or a ball / cylinder centre) and a camera segment that
/// passes it at a chosen distance.
#[derive(Clone, Copy, Debug)]
pub struct BeamCase {
    pub origin: DVec3,
    pub dir: DVec3,
    pub length: f64,
    /// The blur radius.
    pub r: f64,
    pub seg: Segment,
    /// The segment parameter of the closest approach (the foot point).
    pub s_closest: f64,
}

/// Beams of length `[1, 3)` with radius `r ∈ [0.01, 0.1)`. The segment passes the beam
/// point at `t = τ L`, `τ ∈ [−margin, 1 + margin)`, at the distance `q r` along the
/// common normal, `q = √u · reach` (uniform over a disc of radius `reach · r`), so the
/// closest approach is at that point and inside the kernel iff `q ≤ 1`.
pub fn beam_cases(stream: u64, margin: f64, reach: f64) -> Vec<BeamCase> {
    let mut r = rng(stream);
    (0..BATCH)
        .map(|_| {
            let origin = DVec3::new(
                uniform_in(&mut r, -2.0, 2.0),
                uniform_in(&mut r, -2.0, 2.0),
                uniform_in(&mut r, -2.0, 2.0),
            );
            let (dir, w_c) = edge_pair(&mut r);
            let length = uniform_in(&mut r, 1.0, 3.0);
            let radius = uniform_in(&mut r, 0.01, 0.1);
            let t = uniform_in(&mut r, -margin, 1.0 + margin) * length;
            let normal = w_c.cross(dir).normalize();
            let q = uniform(&mut r).sqrt() * reach;
            let foot = origin + dir * t + normal * (q * radius);
            let dist = uniform_in(&mut r, 1.0, 4.0);
            let seg = Segment::new(foot - w_c * dist, w_c, 0.0, 2.0 * dist).expect("valid");
            BeamCase {
                origin,
                dir,
                length,
                r: radius,
                seg,
                s_closest: dist,
            }
        })
        .collect()
}

/// Balls (photon points with radius `r ∈ [0.01, 0.1)`) and segments whose closest
/// approach to the centre is `q r`, `q = √u · reach`, at the middle of the segment.
pub fn ball_cases(stream: u64, reach: f64) -> Vec<BeamCase> {
    let mut r = rng(stream);
    (0..BATCH)
        .map(|_| {
            let centre = DVec3::new(
                uniform_in(&mut r, -2.0, 2.0),
                uniform_in(&mut r, -2.0, 2.0),
                uniform_in(&mut r, -2.0, 2.0),
            );
            let dir = unit_vector(&mut r);
            let radius = uniform_in(&mut r, 0.01, 0.1);
            let w_c = unit_vector(&mut r);
            let q = uniform(&mut r).sqrt() * reach;
            let foot = centre + perpendicular(&mut r, w_c) * (q * radius);
            let dist = uniform_in(&mut r, 1.0, 4.0);
            let seg = Segment::new(foot - w_c * dist, w_c, 0.0, 2.0 * dist).expect("valid");
            BeamCase {
                origin: centre,
                dir,
                length: 0.0,
                r: radius,
                seg,
                s_closest: dist,
            }
        })
        .collect()
}

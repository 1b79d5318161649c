//! The estimators (`estimator` module), one photon primitive against one camera
//! segment per call, primitives built once outside the timed loop.
//!
//! Media: `σ_s = 0.4`, `σ_a = 0.1`, isotropic or Henyey–Greenstein `g = 0.7`.
//! Visibility closures return `true` (the shadow ray is the renderer's cost), so the
//! chord estimators take their cheapest full path: the analytic term. Chord estimators
//! get one uniform number each. Batches are built as in the geometry bench, 89–100%
//! hits ("mixed"; 100% where "all hit" is stated); the exact fraction is counted and
//! printed ("hit" = the estimator returns a non-zero contribution).

use std::hint::black_box;

use criterion::{Criterion, criterion_group};
use photon_kernels::control_variate::ChordSampling;
use photon_kernels::estimator::{
    Contribution, Edge, Medium, PhotonBeam, PhotonPlane, PhotonPoint, PhotonVolume, bb1d, pb2d,
    pb3d, pp3d, qb0d, qb1d, qb1d_from, vb, vp0d,
};
use photon_kernels::geometry::Segment;
use photon_kernels::kernel::Kernel;
use photon_kernels::phase::{HenyeyGreenstein, Isotropic};
use photon_kernels::random::uniform;

mod common;
use common::{
    PlaneCase, ball_cases, beam_cases, plane_cases, report_hits, rng, start_group, volume_cases,
};

const WEIGHT: f64 = 0.8;

fn iso() -> Medium<Isotropic> {
    Medium::new(0.4, 0.1, Isotropic).expect("valid medium")
}

fn hg() -> Medium<HenyeyGreenstein> {
    Medium::new(0.4, 0.1, HenyeyGreenstein::new(0.7).expect("|g| < 1")).expect("valid medium")
}

fn hits(xs: impl Iterator<Item = Option<Contribution>>) -> usize {
    xs.filter(|c| c.is_some_and(|c| c.value != 0.0)).count()
}

/// `(plane, segment, r, u)`, short edges unless `long` (decay `σ_t` on both).
fn planes(
    stream: u64,
    margin: f64,
    slab: bool,
    long: bool,
) -> Vec<(PhotonPlane, Segment, f64, f64)> {
    let mut r = rng(stream + 1000);
    plane_cases(stream, margin, slab)
        .iter()
        .map(|c: &PlaneCase| {
            let edge = |i: usize| {
                if long {
                    Edge::long(c.dirs[i], c.lengths[i], 0.5)
                } else {
                    Edge::short(c.dirs[i], c.lengths[i])
                }
            };
            let plane = PhotonPlane::new(c.origin, edge(0), edge(1), WEIGHT).expect("plane");
            (plane, c.seg, c.r, uniform(&mut r))
        })
        .collect()
}

fn plane_benches(c: &mut Criterion) {
    let mut g = start_group(c, "planes", 0);
    let (iso, hg) = (iso(), hg());
    let cv = ChordSampling::ControlVariate;

    let mixed = planes(1, 0.025, true, false);
    let all = planes(2, 0.0, true, false);
    let long = planes(3, 0.0, true, true);
    for (id, xs) in [
        ("qb1d cv iso (mixed)", &mixed),
        ("qb1d cv iso (all hit)", &all),
    ] {
        report_hits(
            id,
            hits(
                xs.iter()
                    .map(|(p, s, r, u)| qb1d(&iso, p, s, *r, &[*u], cv, |_, _, _| true)),
            ),
            xs.len(),
        );
        g.bench(id, xs, |(p, s, r, u)| {
            qb1d(&iso, p, s, *r, &[*u], cv, |_, _, _| true)
        });
    }
    g.bench("qb1d naive iso (all hit)", &all, |(p, s, r, u)| {
        qb1d(&iso, p, s, *r, &[*u], ChordSampling::Naive, |_, _, _| true)
    });
    g.bench("qb1d cv hg (all hit)", &all, |(p, s, r, u)| {
        qb1d(&hg, p, s, *r, &[*u], cv, |_, _, _| true)
    });
    g.bench("qb1d cv iso long edges (all hit)", &long, |(p, s, r, u)| {
        qb1d(&iso, p, s, *r, &[*u], cv, |_, _, _| true)
    });
    // The same planes stored as a short–short renderer stores them (no edge depths).
    let short: Vec<_> = all
        .iter()
        .map(|&(p, s, r, u)| {
            let plane = PhotonPlane::short(p.frame().origin(), p.edge_a(), p.edge_b(), WEIGHT);
            (plane.expect("short plane"), s, r, u)
        })
        .collect();
    g.bench(
        "qb1d cv iso, short plane (all hit)",
        &short,
        |(p, s, r, u)| qb1d(&iso, p, s, *r, &[*u], cv, |_, _, _| true),
    );
    // From a viewpoint per plane built outside the timed loop (a pinhole camera's).
    let viewed: Vec<_> = short
        .iter()
        .map(|(p, s, r, u)| (p.view_from(s.origin(), *r), s, u))
        .collect();
    g.bench(
        "qb1d_from cv iso, short plane (all hit)",
        &viewed,
        |(v, s, u)| qb1d_from(&iso, v, s, &[**u], cv, |_, _, _| true),
    );
    // The shadow-ray set-up a real closure needs: its arguments must be computed.
    g.bench(
        "qb1d cv iso, shadow ray formed (all hit)",
        &all,
        |(p, s, r, u)| {
            qb1d(&iso, p, s, *r, &[*u], cv, |o, w, t| {
                black_box((o, w, t));
                true
            })
        },
    );

    let mixed = planes(4, 0.025, false, false);
    let all = planes(5, 0.0, false, false);
    for (id, xs) in [("qb0d iso (mixed)", &mixed), ("qb0d iso (all hit)", &all)] {
        report_hits(
            id,
            hits(
                xs.iter()
                    .map(|(p, s, _, _)| qb0d(&iso, p, s, |_, _, _| true)),
            ),
            xs.len(),
        );
        g.bench(id, xs, |(p, s, _, _)| qb0d(&iso, p, s, |_, _, _| true));
    }
    g.bench("qb0d hg (all hit)", &all, |(p, s, _, _)| {
        qb0d(&hg, p, s, |_, _, _| true)
    });
    g.finish();
}

fn beam_benches(c: &mut Criterion) {
    let mut g = start_group(c, "beams", 10);
    let (iso, hg) = (iso(), hg());
    // Axial margin 5%: the closest point is on the beam with probability 1/1.1 ≈ 0.91;
    // radially always inside the kernel (reach 1).
    let mixed: Vec<(PhotonBeam, Segment, f64)> = beam_cases(11, 0.05, 1.0)
        .iter()
        .map(|b| {
            let beam = PhotonBeam::new(b.origin, Edge::short(b.dir, b.length), WEIGHT);
            (beam.expect("beam"), b.seg, b.r)
        })
        .collect();
    let all: Vec<(PhotonBeam, Segment, f64)> = beam_cases(12, 0.0, 1.0)
        .iter()
        .map(|b| {
            let beam = PhotonBeam::new(b.origin, Edge::long(b.dir, b.length, 0.5), WEIGHT);
            (beam.expect("beam"), b.seg, b.r)
        })
        .collect();
    let id = "bb1d box iso (mixed)";
    report_hits(
        id,
        hits(
            mixed
                .iter()
                .map(|(b, s, r)| bb1d(&iso, b, s, Kernel::Box, *r)),
        ),
        mixed.len(),
    );
    g.bench(id, &mixed, |(b, s, r)| bb1d(&iso, b, s, Kernel::Box, *r));
    g.bench("bb1d box iso long (all hit)", &all, |(b, s, r)| {
        bb1d(&iso, b, s, Kernel::Box, *r)
    });
    g.bench("bb1d epanechnikov hg long (all hit)", &all, |(b, s, r)| {
        bb1d(&hg, b, s, Kernel::Epanechnikov, *r)
    });
    g.finish();
}

fn volume_benches(c: &mut Criterion) {
    let mut g = start_group(c, "volumes", 20);
    let iso = iso();
    let mut r = rng(21);
    // Margin 2% per axis: at least 1/1.04³ ≈ 0.89 of the targets are inside.
    let xs: Vec<(PhotonVolume, Segment, (f64, f64), f64)> = volume_cases(22, 0.02)
        .iter()
        .map(|c| {
            let e = |i: usize| Edge::short(c.dirs[i], c.lengths[i]);
            let v = PhotonVolume::new(c.origin, e(0), e(1), e(2), WEIGHT).expect("volume");
            let camera = (c.s_target, 0.5 + uniform(&mut r));
            (v, c.seg, camera, uniform(&mut r))
        })
        .collect();
    let cv = ChordSampling::ControlVariate;
    report_hits(
        "vb cv iso",
        hits(
            xs.iter()
                .map(|(v, s, _, u)| vb(&iso, v, s, &[*u], cv, |_, _, _| true)),
        ),
        xs.len(),
    );
    g.bench("vb cv iso", &xs, |(v, s, _, u)| {
        vb(&iso, v, s, &[*u], cv, |_, _, _| true)
    });
    report_hits(
        "vp0d iso",
        hits(
            xs.iter()
                .map(|(v, s, cam, _)| vp0d(&iso, v, s, *cam, |_, _, _| true)),
        ),
        xs.len(),
    );
    g.bench("vp0d iso", &xs, |(v, s, cam, _)| {
        vp0d(&iso, v, s, *cam, |_, _, _| true)
    });
    g.finish();
}

fn point_benches(c: &mut Criterion) {
    let mut g = start_group(c, "points", 30);
    let (iso, hg) = (iso(), hg());
    // Closest approach (and, for pp3d, the camera point) at q r from the photon, q
    // uniform over a disc of radius 1.05: inside the kernel with probability ≈ 0.907.
    let xs: Vec<(PhotonPoint, Segment, f64, (f64, f64))> = ball_cases(31, 1.05)
        .iter()
        .map(|b| {
            let p = PhotonPoint::new(b.origin, b.dir, WEIGHT).expect("point");
            (p, b.seg, b.r, (b.s_closest, 1.3))
        })
        .collect();
    g.hits_for_following(
        "points (inside kernel)",
        hits(xs.iter().map(|(p, s, r, _)| pb3d(&iso, p, s, *r))),
        xs.len(),
    );
    g.bench("pp3d box iso", &xs, |(p, s, r, cam)| {
        pp3d(&iso, p, s, *cam, Kernel::Box, *r)
    });
    g.bench("pp3d epanechnikov hg", &xs, |(p, s, r, cam)| {
        pp3d(&hg, p, s, *cam, Kernel::Epanechnikov, *r)
    });
    g.bench("pb2d box iso", &xs, |(p, s, r, _)| {
        pb2d(&iso, p, s, Kernel::Box, *r)
    });
    g.bench("pb2d epanechnikov hg", &xs, |(p, s, r, _)| {
        pb2d(&hg, p, s, Kernel::Epanechnikov, *r)
    });
    g.bench("pb3d iso", &xs, |(p, s, r, _)| pb3d(&iso, p, s, *r));
    g.bench("pb3d hg", &xs, |(p, s, r, _)| pb3d(&hg, p, s, *r));
    g.finish();
}

criterion_group!(
    benches,
    plane_benches,
    beam_benches,
    volume_benches,
    point_benches
);
fn main() {
    benches();
    common::finish();
}

//! Geometric queries (`geometry` module): ray–parallelogram hit and slab chord (with
//! the frame built once per primitive, outside the timed loop), parallelepiped, ball
//! and cylinder chords, closest approach of two lines, point–segment distance, the
//! orthonormal basis, and the per-primitive frame constructions themselves.
//!
//! Each batch holds 1024 distinct primitives with one segment each (a renderer's
//! candidate list), generated in `common`. Segments are aimed at a point of the
//! primitive's support enlarged by a small margin so that 84–99% hit ("mixed"); the
//! exact fraction is counted and printed. The hot kernels also run on an all-hit batch.

use criterion::{Criterion, criterion_group};
use photon_kernels::geometry::{
    Parallelepiped, Parallelogram, Segment, ball_chord, closest_approach, cylinder_chord,
    orthonormal_basis, point_segment_distance,
};

mod common;
use common::{
    PlaneCase, ball_cases, beam_cases, plane_cases, report_hits, start_group, volume_cases,
};

fn frame(c: &PlaneCase) -> Parallelogram {
    Parallelogram::new(c.origin, c.dirs[0] * c.lengths[0], c.dirs[1] * c.lengths[1])
        .expect("non-degenerate")
}

/// `(frame, segment, r)` with the frame precomputed.
fn planes(stream: u64, margin: f64, slab: bool) -> Vec<(Parallelogram, Segment, f64)> {
    plane_cases(stream, margin, slab)
        .iter()
        .map(|c| (frame(c), c.seg, c.r))
        .collect()
}

fn plane_benches(c: &mut Criterion) {
    let mut g = start_group(c, "parallelogram", 0);

    // Margin 0.025: the crossing is inside [0, 1]² with probability 1/1.05² ≈ 0.907.
    let mixed = planes(1, 0.025, false);
    let all = planes(2, 0.0, false);
    for (id, xs) in [("hit (mixed)", &mixed), ("hit (all hit)", &all)] {
        report_hits(
            id,
            xs.iter().filter(|(p, s, _)| p.hit(s).is_some()).count(),
            xs.len(),
        );
        g.bench(id, xs, |(p, s, _)| p.hit(s));
    }

    let mixed = planes(3, 0.025, true);
    let all = planes(4, 0.0, true);
    for (id, xs) in [
        ("slab_chord (mixed)", &mixed),
        ("slab_chord (all hit)", &all),
    ] {
        let hits = xs
            .iter()
            .filter(|(p, s, r)| p.slab_chord(s, *r).is_some())
            .count();
        report_hits(id, hits, xs.len());
        g.bench(id, xs, |(p, s, r)| p.slab_chord(s, *r));
    }

    // From a viewpoint built outside the timed loop: what a renderer pays per camera
    // ray once it has built one per plane for its pinhole camera.
    let viewed: Vec<_> = all
        .iter()
        .map(|(p, s, r)| (p.viewpoint(s.origin(), *r), *s))
        .collect();
    g.bench("Viewpoint::slab_chord (all hit)", &viewed, |(v, s)| {
        v.slab_chord(s)
    });

    g.bench("coordinates", &mixed, |(p, s, _)| p.coordinates(s.origin()));

    // The per-primitive cost that the queries above do not pay.
    let raw = plane_cases(5, 0.0, false);
    g.bench("Parallelogram::new", &raw, |c| {
        Parallelogram::new(c.origin, c.dirs[0] * c.lengths[0], c.dirs[1] * c.lengths[1])
    });
    g.finish();
}

fn chord_benches(c: &mut Criterion) {
    let mut g = start_group(c, "chords", 10);

    // Margin 0.02 per axis: at least 1/1.04³ ≈ 0.89 of the targets are inside.
    let raw = volume_cases(11, 0.02);
    let boxes: Vec<(Parallelepiped, Segment)> = raw
        .iter()
        .map(|c| {
            let [a, b, d] = c.dirs;
            let [la, lb, ld] = c.lengths;
            let p = Parallelepiped::new(c.origin, a * la, b * lb, d * ld).expect("volume");
            (p, c.seg)
        })
        .collect();
    report_hits(
        "parallelepiped chord",
        boxes.iter().filter(|(p, s)| p.chord(s).is_some()).count(),
        boxes.len(),
    );
    g.bench("parallelepiped chord", &boxes, |(p, s)| p.chord(s));
    g.bench("Parallelepiped::new", &raw, |c| {
        let [a, b, d] = c.dirs;
        let [la, lb, ld] = c.lengths;
        Parallelepiped::new(c.origin, a * la, b * lb, d * ld)
    });

    // Closest approach at q r, q uniform over a disc of radius 1.05: 1/1.05² ≈ 0.907 hit.
    let balls = ball_cases(12, 1.05);
    report_hits(
        "ball chord",
        balls
            .iter()
            .filter(|b| ball_chord(&b.seg, b.origin, b.r).is_some())
            .count(),
        balls.len(),
    );
    g.bench("ball chord", &balls, |b| ball_chord(&b.seg, b.origin, b.r));

    // Radially inside with probability 1/1.05², axially 1/1.1: ≈ 0.82 hit (a segment
    // missing the caps can still clip the cylinder, so the count is somewhat higher).
    let beams = beam_cases(13, 0.05, 1.05);
    report_hits(
        "cylinder chord",
        beams
            .iter()
            .filter(|b| cylinder_chord(&b.seg, b.origin, b.dir, b.length, b.r).is_some())
            .count(),
        beams.len(),
    );
    g.bench("cylinder chord", &beams, |b| {
        cylinder_chord(&b.seg, b.origin, b.dir, b.length, b.r)
    });

    // The lines are never parallel here (|w_c × w_b| > 0.2): always the full path.
    g.bench("closest_approach", &beams, |b| {
        closest_approach(&b.seg, b.origin, b.dir)
    });
    g.bench("point_segment_distance", &balls, |b| {
        point_segment_distance(&b.seg, b.origin)
    });
    g.bench("orthonormal_basis", &balls, |b| {
        orthonormal_basis(b.seg.dir())
    });
    g.finish();
}

criterion_group!(benches, plane_benches, chord_benches);
fn main() {
    benches();
    common::finish();
}

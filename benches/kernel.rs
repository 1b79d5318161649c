//! Density-estimation kernels (`kernel` module): `K1`, `K2`, `K3`, box and
//! Epanechnikov.
//!
//! Inputs: radius `r ∈ [0.01, 1)`, distance `d = q r` with `q ∈ [0, 1.1)`: about 91%
//! inside the support (the full path; outside is an early return of 0), counted and
//! printed.

use criterion::{Criterion, criterion_group};
use photon_kernels::kernel::Kernel;
use photon_kernels::random::uniform;

mod common;
use common::{BATCH, rng, start_group, uniform_in};

/// `(d, r)`.
fn inputs() -> Vec<(f64, f64)> {
    let mut r = rng(1);
    (0..BATCH)
        .map(|_| {
            let radius = uniform_in(&mut r, 0.01, 1.0);
            (1.1 * uniform(&mut r) * radius, radius)
        })
        .collect()
}

fn kernel_benches(c: &mut Criterion) {
    let mut g = start_group(c, "kernel", 0);
    let xs = inputs();
    g.hits_for_following(
        "kernel (d <= r)",
        xs.iter().filter(|(d, r)| d <= r).count(),
        xs.len(),
    );
    for (name, k) in [("box", Kernel::Box), ("epanechnikov", Kernel::Epanechnikov)] {
        g.bench(&format!("{name} k1"), &xs, |&(d, r)| k.k1(d, r));
        g.bench(&format!("{name} k2"), &xs, |&(d, r)| k.k2(d, r));
        g.bench(&format!("{name} k3"), &xs, |&(d, r)| k.k3(d, r));
    }
    g.finish();
}

criterion_group!(benches, kernel_benches);
fn main() {
    benches();
    common::finish();
}

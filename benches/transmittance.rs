//! Transmittance, chord integrals and free-flight sampling (`transmittance` module).
//!
//! Inputs: `σ_t ∈ [0.05, 2)`, chord starts `s0 ∈ [0, 5)`, lengths `Δ ∈ [0.01, 2)`,
//! distances `t ∈ [0, 5)`, uniform numbers in `[0, 1)`. Every input is valid, so every
//! call takes the full path (hit fraction 1).

use criterion::{Criterion, criterion_group};
use photon_kernels::random::uniform;
use photon_kernels::transmittance::{
    affine_chord_integral, chord_integral, free_flight_cdf, sample_chord, sample_free_flight,
    transmittance,
};

mod common;
use common::{BATCH, rng, start_group, uniform_in};

/// `(σ_t, s0, s1, u)`.
fn chord_inputs() -> Vec<(f64, f64, f64, f64)> {
    let mut r = rng(1);
    (0..BATCH)
        .map(|_| {
            let sigma = uniform_in(&mut r, 0.05, 2.0);
            let s0 = uniform_in(&mut r, 0.0, 5.0);
            let s1 = s0 + uniform_in(&mut r, 0.01, 2.0);
            (sigma, s0, s1, uniform(&mut r))
        })
        .collect()
}

fn transmittance_benches(c: &mut Criterion) {
    let mut g = start_group(c, "transmittance", 0);
    let inputs = chord_inputs();
    g.bench("transmittance", &inputs, |&(sig, _, s1, _)| {
        transmittance(sig, s1)
    });
    g.bench("chord_integral", &inputs, |&(sig, s0, s1, _)| {
        chord_integral(sig, s0, s1)
    });
    // c0 = σ_t s0 / 4 and c1 of either sign, as long photon edges give.
    g.bench("affine_chord_integral", &inputs, |&(sig, s0, s1, u)| {
        affine_chord_integral(0.25 * sig * s0, sig * (u - 0.3), s0, s1)
    });
    g.bench("sample_free_flight", &inputs, |&(sig, _, _, u)| {
        sample_free_flight(sig, u)
    });
    g.bench("free_flight_cdf", &inputs, |&(sig, _, s1, _)| {
        free_flight_cdf(sig, s1)
    });
    g.bench("sample_chord", &inputs, |&(sig, s0, s1, u)| {
        sample_chord(sig, s0, s1, u)
    });
    g.finish();
}

criterion_group!(benches, transmittance_benches);
fn main() {
    benches();
    common::finish();
}

//! Phase functions (`phase` module): value, cosine sampling and direction sampling for
//! the isotropic and the Henyey–Greenstein phase function.
//!
//! Inputs: cosines uniform in `[−1, 1)`, uniform numbers in `[0, 1)`, incoming
//! directions uniform on the sphere; HG at `g = 0.7` (forward scattering, the common
//! case; the code path does not depend on `|g|`, only on its sign). Every input is
//! valid, so every call takes the full path (hit fraction 1).

use criterion::{Criterion, criterion_group};
use glam::DVec3;
use photon_kernels::phase::{HenyeyGreenstein, Isotropic, Phase};
use photon_kernels::random::uniform;

mod common;
use common::{BATCH, rng, start_group, unit_vector};

/// `(cos, [u0, u1], w_in, w_out)`.
type Input = (f64, [f64; 2], DVec3, DVec3);

fn inputs() -> Vec<Input> {
    let mut r = rng(1);
    (0..BATCH)
        .map(|_| {
            let cos = 1.0 - 2.0 * uniform(&mut r);
            let u = [uniform(&mut r), uniform(&mut r)];
            (cos, u, unit_vector(&mut r), unit_vector(&mut r))
        })
        .collect()
}

fn phase_benches(c: &mut Criterion) {
    let mut g = start_group(c, "phase", 0);
    let xs = inputs();
    let hg = HenyeyGreenstein::new(0.7).expect("|g| < 1");
    g.bench("isotropic eval", &xs, |&(cos, ..)| Isotropic.eval(cos));
    g.bench("hg eval", &xs, |&(cos, ..)| hg.eval(cos));
    g.bench("hg eval_one_minus_cos", &xs, |&(cos, ..)| {
        hg.eval_one_minus_cos(1.0 - cos)
    });
    g.bench("isotropic sample_cos", &xs, |&(_, u, ..)| {
        Isotropic.sample_cos(u[0])
    });
    g.bench("hg sample_cos", &xs, |&(_, u, ..)| hg.sample_cos(u[0]));
    g.bench("isotropic sample", &xs, |&(_, u, w, _)| {
        Isotropic.sample(w, u)
    });
    g.bench("hg sample", &xs, |&(_, u, w, _)| hg.sample(w, u));
    g.bench("hg pdf", &xs, |&(_, _, w, v)| hg.pdf(w, v));
    g.finish();
}

criterion_group!(benches, phase_benches);
fn main() {
    benches();
    common::finish();
}

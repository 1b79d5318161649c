//! The bounds of the accuracy table, in units of ε, each with its reason: the one
//! place they are written down (`tests/support/tolerance.rs` points here).
//!
//! A bound applies to the row's declared measure (`rel` or `cond`, see
//! [`measure`](super::measure)) and to the maximum over the row's inputs. Every row
//! must also show 0 existence mismatches (the generators keep inputs far from
//! support boundaries, so disagreement on *whether* there is a result is a bug).
//! Lookup takes the first line that matches kernel, output and regime (`None` matches
//! every regime), so regime-specific lines come first.

use super::Regime;

/// A bound with its reason.
#[derive(Clone, Copy, Debug)]
pub struct Bound {
    /// The kernel.
    pub kernel: &'static str,
    /// The output row.
    pub output: &'static str,
    /// The regime, or every regime.
    pub regime: Option<Regime>,
    /// The bound on the maximum error, in ε.
    pub eps: f64,
    /// Why.
    pub reason: &'static str,
}

const fn b(
    kernel: &'static str,
    output: &'static str,
    regime: Option<Regime>,
    eps: f64,
    reason: &'static str,
) -> Bound {
    Bound {
        kernel,
        output,
        regime,
        eps,
        reason,
    }
}

/// The table. Measured maxima at the time of writing are noted where a bound has
/// headroom, so a reader can see how much.
pub const BOUNDS: &[Bound] = &[
    // transmittance
    b(
        "transmittance",
        "value",
        None,
        2.0,
        "exp of one rounded product: ½ ε in σt, amplified by κ = τ (that is `cond`), plus the crate's table-driven exp (< 0.52 ulp)",
    ),
    b(
        "chord_integral",
        "value",
        None,
        4.0,
        "e^{−σs0}·Δ·(−expm1(−σΔ))/(σΔ): five roundings and two libm calls, each ≤ 1 ulp; no cancellation (measured ≤ 0.9)",
    ),
    b(
        "affine_chord_integral",
        "value",
        None,
        4.0,
        "as chord_integral, one more product in the exponent (its cancellation at huge depth is the inputs': `cond`)",
    ),
    b(
        "sample_free_flight",
        "ℓ",
        None,
        2.0,
        "−log1p(−u)/σ: log1p ≤ 1 ulp and one division; 1 − u never formed",
    ),
    b(
        "sample_chord",
        "s",
        None,
        4.0,
        "log1p(u·expm1(−τ)): two libm calls, four roundings; near u → 1 at large τ the offset is ill-conditioned in u (`cond`)",
    ),
    // phase
    b(
        "HG eval",
        "f_p",
        None,
        4.0,
        "denominator (1 ∓ g)² + 2|g|(1 ∓ cos), a sum of non-negative terms with 1 ∓ g and 1 ∓ cos exact near the peak; ~7 roundings and a sqrt",
    ),
    b(
        "HG eval_one_minus_cos",
        "f_p",
        None,
        4.0,
        "as HG eval, from 1 − cos directly",
    ),
    b(
        "HG sample_cos",
        "cos",
        None,
        4.0,
        "cos = 1 − (1 − cos) or (1 + cos) − 1 from products of non-negative factors: ≤ 8 roundings relative to the smaller of 1 ∓ cos",
    ),
    b(
        "HG sample_cos",
        "sin",
        None,
        4.0,
        "√((1 − cos)(1 + cos)) from the two cancellation-free products: ~9 roundings, halved by the root",
    ),
    b(
        "HG sample_cos",
        "1−cos as sin²/(1+cos)",
        None,
        8.0,
        "the sin bound doubled by the square, plus the caller's three roundings",
    ),
    // kernel
    b(
        "kernel box",
        "K1, K2, K3",
        None,
        2.0,
        "a constant over rⁿ: at most three roundings",
    ),
    b(
        "kernel Epanechnikov",
        "K1, K2, K3",
        None,
        4.0,
        "(1 − q)(1 + q)·c/rⁿ, q = d/r rounded: five roundings; the cancellation of 1 − q as q → 1 is the inputs' (`cond`)",
    ),
    // geometry
    b(
        "slab_chord",
        "s−, s+",
        None,
        4.0,
        "per constraint a difference, two dot products and a division in the plane's local frame: backward stable (measured ≤ 0.5)",
    ),
    b(
        "Parallelepiped::chord",
        "s−, s+",
        None,
        4.0,
        "as slab_chord, with the dual frame (b×d, d×a, a×b)/det",
    ),
    b(
        "ball_chord",
        "s−, s+",
        None,
        4.0,
        "−q·w ± √(r² − |q⊥|²) from the perpendicular offset: no b² − ac cancellation (measured ≤ 1)",
    ),
    b(
        "cylinder_chord",
        "s−, s+",
        None,
        4.0,
        "the radial quadratic around its vertex as in ball_chord, caps as a slab",
    ),
    b(
        "Parallelogram::hit",
        "s",
        None,
        4.0,
        "−q·n̂ / (w·n̂): two dot products and a division",
    ),
    b(
        "Parallelogram::hit",
        "α, β",
        None,
        4.0,
        "affine coordinates along the segment through the dual vectors, evaluated at s",
    ),
    b(
        "closest_approach",
        "distance",
        None,
        4.0,
        "|q·n|/|n| with n = w × w_b: cross and dot products, one root, one division",
    ),
    b(
        "closest_approach",
        "s, t",
        None,
        4.0,
        "(q × w_b)·n / |n|² and (q × w)·n / |n|²: no 1 − (w·w_b)² cancellation",
    ),
    // jacobian
    b(
        "jacobian::beam_beam",
        "J",
        None,
        2.0,
        "|w_b × w_c|: six products, three differences, a root; the cancellation of nearly parallel inputs is theirs (`cond`)",
    ),
    b(
        "jacobian::plane_ray",
        "J",
        None,
        2.0,
        "|(w_a × w_b)·w_c|: a cross and a dot product",
    ),
    b("jacobian::plane_area", "J", None, 2.0, "as beam_beam"),
    b(
        "jacobian::volume",
        "J",
        None,
        2.0,
        "|w_a·(w_b × w_c)|: a cross and a dot product",
    ),
    // estimator values
    b(
        "qb0d",
        "value",
        None,
        8.0,
        "a product of ~10 rounded factors (σ_s², f_p ≤ 4 ε, e^{−…}, Φ, 1/J) and a backward-stable hit (measured ≤ 1)",
    ),
    b(
        "qb1d",
        "value",
        None,
        8.0,
        "as qb0d with the slab chord and affine_chord_integral (≤ 4 ε) in place of the hit; given the kernel's own chord ends, the rest measures ≤ 1.5 ε",
    ),
    b(
        "qb1d_from",
        "value",
        None,
        64.0,
        "qb1d with the chord measured from the camera (`Viewpoint::slab_chord`): its ends are rounded at their distance s from it, ε s against a chord Δ, which the inputs' conditioning does not include; measured 10 ε (typical) and 46 ε (small τ, the generator's shortest chords), ≤ 2.5 ε elsewhere (far cameras fall back to slab_chord); slab_chord itself measures from the plane's crossing and gives qb1d ≤ 4 ε",
    ),
    b(
        "bb1d (Epanechnikov)",
        "value",
        None,
        8.0,
        "as qb0d with the closest approach and K1 (≤ 4 ε)",
    ),
    b(
        "pb3d",
        "value",
        None,
        8.0,
        "as qb0d with the ball chord and chord_integral (≤ 4 ε) (measured ≤ 3)",
    ),
    b(
        "vb",
        "value",
        None,
        8.0,
        "as qb1d with the parallelepiped chord; given the kernel's own chord ends, the rest measures ≤ 1 ε",
    ),
];

/// The line for a row; a row without one gets bound 0 (and fails), so that a new row
/// cannot pass unbounded.
#[must_use]
pub fn bound(kernel: &str, output: &str, regime: Regime) -> Bound {
    BOUNDS
        .iter()
        .find(|b| b.kernel == kernel && b.output == output && b.regime.is_none_or(|r| r == regime))
        .copied()
        .unwrap_or(Bound {
            kernel: "",
            output: "",
            regime: None,
            eps: 0.0,
            reason: "no bound written down",
        })
}

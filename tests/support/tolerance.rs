//! Every tolerance of the test suite, in one table, each with its reason.
//!
//! Relative tolerances are in units of f64 ε (`f64::EPSILON`, 2.2e-16) where the
//! comparison is against an exact or higher-precision value; statistical bounds are in
//! standard errors. A test that needs a new tolerance adds a line here, never a literal
//! at the call site.

/// f64 machine epsilon, the unit of the table.
pub const EPS: f64 = f64::EPSILON;

// --- Closed forms against quadrature (tests/quadrature.rs) ---

/// Relative error asked of each double-exponential piece (of its rough magnitude). Not
/// a comparison tolerance: DE stops once its error estimate is below this, or at its
/// ~385-point cap; the comparison tolerances below are what it achieves.
pub const QUAD_TARGET_REL: f64 = 1e-15;
/// Chord integral against DE over pieces of optical depth ≤ 1: each piece of the entire
/// integrand `e^{-|c1| u}` converges to ~ε; the pieces fall off geometrically, so their
/// sum adds ~2ε relative; the routine's `exp`, `expm1`, product and quotient ≤ 4ε; the
/// reference's prefactor `exp` 1ε. Measured ≤ 4ε over the sweep; 16ε.
pub const CHORD_QUAD_REL: f64 = 16.0 * EPS;
/// Exponent conditioning where two routes form the exponent of an integrand
/// differently (Q-B1D single segment), in units of `ε ×` the exponent's magnitude: each
/// route rounds `σ_t s + k_a t_a α + k_b t_b β` ≤ 2 times, an absolute exponent error
/// that is a relative error of the integral.
pub const CHORD_EXPONENT_ULPS: f64 = 4.0;
/// `c1 = 0`: `Δ e^{-c0}` by the crate (libm `exp`, one product) against std `exp` and
/// one product: ≤ 1 ulp per `exp` and ½ per product on each side.
pub const CHORD_C1_ZERO_REL: f64 = 4.0 * EPS;
/// Chord endpoints, crossings and local coordinates against the test's predicates, in
/// units of `ε ×` the magnitude of the quantities each constraint is computed from
/// (`|o| + |c| + |s| + r` for a ball, the Cramer residual times the dual-vector norm for
/// a polytope), divided by the constraint's slope (or √(2·/curvature) at a tangency):
/// each route forms `o + s w`, subtracts the corner and takes ≤ 3 dot products or a 3×3
/// determinant ratio, ≤ 4 roundings per route, doubled for the two routes.
pub const CHORD_ENDPOINT_ULPS: f64 = 8.0;
/// Kernel mass `∫ K_n` over the support: DE of a polynomial (box: constant) on one
/// interval is exact to a few ε; the kernel's constant and `r^n` add ≤ 4 roundings.
pub const KERNEL_MASS_REL: f64 = 16.0 * EPS;
/// Phase mass `∫ 2π f_p dcos` by DE over ≤ 30 geometric pieces towards the peak (each
/// with its end values integrated exactly, so DE's truncated tails do not count): ~ε
/// per piece, and the pieces' masses are comparable, so the sum adds a few ε; f_p's
/// own ≤ 4 roundings. Measured ≤ 2ε; 16ε.
pub const PHASE_MASS_REL: f64 = 16.0 * EPS;
/// Mean cosine `∫ 2π cos f_p dcos` against `g`, absolute: the integrand is O(1) and its
/// odd part cancels, so the quadrature error is absolute, as for the mass.
pub const PHASE_MEAN_ABS: f64 = 16.0 * EPS;
/// `∫ 2π (1 − cos) f_p` against `1 − g` from `eval_one_minus_cos` with exact `1 − cos`
/// nodes (g ≥ 0): relative, as for the mass (the integrand is positive, no cancellation).
pub const PHASE_MOMENT_REL: f64 = 16.0 * EPS;
/// `eval(cos)` at a node `cos = 1 ∓ x`, rounded by ≤ ε/2, is off by a relative
/// `3|g| (ε/2) / d`, `d = 1 + g² − 2g cos ≥ (1 − |g|)²`: the mass and mean-cosine
/// tolerances of `eval` add `1.5 ε |g| / (1 − |g|)²` (3.3e-8 at g = 0.9999).
pub const PHASE_COS_ROUNDING_ULPS: f64 = 1.5;
/// Q-B1D camera phase: the crate and the test form `cos = −ŵ_b · w_c` from differently
/// rounded unit vectors (≤ 4ε apart), and the test's textbook HG denominator cancels;
/// with HG's sensitivity `3|g|/d`, both are ≤ this many ulps of `(1 + g² + 2|g cos|)/d`.
pub const QB1D_PHASE_ULPS: f64 = 8.0;
/// `∫∫ qb1d dx dy` over an orthographic family against the nested 3D prism integral:
/// 2D DE of a piecewise-smooth function split at every kink (inner errors, ~1e-15, feed
/// the outer rule as noise; chords near the silhouette are short and ill-conditioned
/// but carry little mass), against 3D DE of an entire one. Measured ≤ 7e-14 (heavy run); 1e-12.
pub const QB1D_FAMILY_REL: f64 = 1e-12;
/// One segment's qb1d against the prefactor times split quadrature of the chord
/// integral (plus the endpoint, exponent and phase terms stated at the call site):
/// ≤ 61 pieces of a few ε, the prefactor's ≤ 8 roundings on each side.
pub const QB1D_SEGMENT_REL: f64 = 128.0 * EPS;
/// qb1d/qb0d against `sinh(c1 δ)/(c1 δ)`, in ulps of `1 + |c1| s* + (|o − p| + s*)/δ`:
/// the chord's ends are rounded at ε (|o − p| + s*) over a length 2δ, exponents of size
/// |c1| s* at ε; ≤ 8 such roundings in the two estimators together, doubled.
pub const QB1D_LIMIT_ULPS: f64 = 16.0;

// --- Samplers (tests/samplers.rs) ---

/// Family-wise significance of the sampler chi-square suite: the chance that correct
/// samplers fail any one of its tests; each test rejects at its Šidák share
/// `1 - (1 - α_family)^(1/m)` (see `support::chi2::sidak_alpha`).
pub const CHI2_ALPHA_FAMILY: f64 = 0.01;
/// Cells expecting fewer samples are pooled into one (Cochran's rule: Pearson's
/// statistic is close to χ²-distributed only when every expected count is ≳ 5).
pub const CHI2_MIN_EXPECTED: f64 = 5.0;
/// Absolute error target of the quadrature of the pdf over one cell (a probability): at
/// 1e7 samples it moves an expected count by 1e-5, far below the √count noise.
pub const CHI2_CELL_QUADRATURE_ABS: f64 = 1e-12;
/// Allowed `|Σ cell probabilities - 1|`: the pdf must be normalised over the binned
/// domain; bound = up to 1e4 cells times the per-cell quadrature target.
pub const CHI2_PDF_MASS: f64 = 1e-8;
/// Relative error of the regularised upper incomplete gamma `Q(a, x)` against closed
/// forms, for `a ≤ 500`, `x ≤ 1200`: the exponent `a ln x - x - lnΓ(a)` has terms up to
/// ~5e3, each rounded at ε (≈ 1e-12 in `Q`), plus series/continued-fraction truncation at ε.
pub const GAMMA_Q_REL: f64 = 1e-11;
/// `1 - (1 - sidak_alpha(α, m))^m` against `α`, in units of the check's own rounding
/// count `(m/2 + log2 m + 1) ε` (the rounding of `1 - α'` raised to the `m`-th power,
/// and the products of `powi`).
pub const SIDAK_ROUNDTRIP_ULPS: f64 = 1.0;
/// p-value at a 3-decimal χ² table entry: rounding of 5e-4 in `x` times the χ² density
/// there (< 0.03 for the tabulated 95% points used) moves `p` by < 1.5e-5.
pub const CHI2_TABLE_P_ABS: f64 = 2e-5;
/// Kolmogorov limit p-value at its tabulated 95% and 99% points 1.3581 and 1.6276:
/// rounding 5e-5 times the limit density there (< 0.28) is < 1.4e-5.
pub const KS_TABLE_P_ABS: f64 = 2e-5;
/// `|‖w_out‖ - 1|` of a phase-sampled direction: `(cos, sin)` consistent to ~17ε (below),
/// `sincos` and the unit basis vectors to a few ε each; linear worst case ≈ 15ε in length.
pub const SAMPLED_DIR_UNIT: f64 = 16.0 * EPS;
/// `|cos² + sin² - 1|` of `sample_cos`: `sin² = (1-cos)(1+cos)` from factors each
/// rounded ≤ ~12 times (linear worst case ~12ε, if no factor cancels, as its doc
/// states), plus rounding of `cos`, `sqrt` and the check itself (~4ε).
pub const SAMPLE_COS_PYTHAGORAS: f64 = 20.0 * EPS;
/// Crate `f_p` against the textbook HG formula, in units of `ε (1 + κ)`, `κ = (1 + g² +
/// 2|g cos|) / (1 + g² - 2g cos)` the cancellation factor of the textbook denominator:
/// ≤ 3 roundings there times the 3/2 power (~4.5), plus ≤ 6 roundings elsewhere in
/// either formula, rounded up to 8.
pub const HG_HAND_ULPS: f64 = 8.0;
/// `free_flight_cdf(sample_free_flight(u))` against `u`, relative: `log1p`, the division
/// by σ, the product σℓ (their error scaled by `(1-u)(-ln(1-u))/u ≤ 1`) and `expm1`,
/// one ε each.
pub const FREE_FLIGHT_CDF_INVERSE_REL: f64 = 4.0 * EPS;
/// The truncated-exponential cdf of `sample_chord`'s `s` (from `s0 = 0`) against `u`,
/// relative: 8 roundings (`expm1`, product, `log1p`, two scalings and the cdf's own three);
/// the composition is well conditioned (sensitivity `σs e^{-σs}/(1-e^{-σs}) ≤ 1`).
pub const CHORD_CDF_INVERSE_REL: f64 = 8.0 * EPS;
/// `sample_chord`'s weight against the hand form `e^{-σ s0}(1 - e^{-τ})/σ`, relative: ≤ 6
/// one-ulp operations between the two routes; `τ`'s rounding enters with factor ≤ 1.
pub const CHORD_WEIGHT_REL: f64 = 8.0 * EPS;

// --- Unbiasedness and consistency (tests/unbiased.rs) ---

/// The unbiasedness bound `|mean − exact| < 5 σ̂/√N`: a two-sided normal tail of 5.7e-7
/// per configuration, so ~1e-3 over the ~1.2e3 checks of the file. Occlusion and
/// sample sizes are chosen so that the mean is close to normal: ≥ 80 draws of each kind
/// (visible, occluded) and `|skew|/√N ≤ UNBIASED_SKEW_ROOT_N`.
pub const UNBIASED_SIGMA: f64 = 5.0;
/// A family of `M` z-scores passes if `mean z² ≤ 1 + 6 √(2/M)`: `Σ z²` is `χ²_M`
/// (mean `M`, sd `√(2M)`); 6 sd is a tail (Wilson–Hilferty) of 2e-5 at `M = 20`,
/// 6e-7 at `M = 100`, 1e-7 at `M = 400`.
/// It catches a bias spread thinly over many configurations.
pub const UNBIASED_CHI2_SIGMA: f64 = 6.0;
/// Target of each double-exponential panel, relative to `|f(mid)|·width`: panels have
/// optical depth ≤ 1/2, where the rule reaches ~ε with a few dozen points.
pub const UNBIASED_QUAD_REL: f64 = 1e-13;
/// Deterministic allowance relative to `∫ T` (added to the 5σ bound, and the whole bound
/// where σ̂ = 0: fully visible control variates, deterministic P-B3D): panel targets
/// 1e-13, plus exponents up to ~150 rounded differently by the crate and here (≤ 10
/// roundings, 150 · 10 · ε ≈ 3e-13 in `T`), ×100.
pub const UNBIASED_FLOOR_REL: f64 = 1e-10;
/// Deterministic allowance for the chord endpoints, relative to the segment's extent
/// (times `max T`): the crate and this file clip the same affine coordinates with
/// different roundings; a ray grazing at `|cos θ| ≥ 1e-4` amplifies them by `1/|cos θ|`,
/// ≤ 1e4 · 8ε ≈ 2e-11; a ball chord grazing at `1 − d/r ≥ 1e-6` gets
/// `δ(half) ≈ ε |q| / √(2e-6) ≲ 1e-12 |q|`.
pub const UNBIASED_ENDPOINT_REL: f64 = 1e-10;
/// Self-check of the 2D Q-B0D reference: panel counts doubled in both dimensions must
/// change it by less than this, relative. Both routes are ~1e-13 accurate when every
/// visibility kink is a panel boundary; a missed kink leaves ~1e-5.
pub const UNBIASED_QB0D_REFINE_REL: f64 = 1e-9;
/// Largest `|skewness| / √N` of a single-sample estimate (exact, by quadrature) for
/// which the 5σ rule is applied; `N` is raised to meet it. The Edgeworth correction to
/// the normal tail at 5σ is `φ(5) (skew/(6√N)) (5² − 1)` ≈ 3e-7 at 0.05: the false-alarm
/// rate stays within ~2× of the nominal 5.7e-7, and `σ̂²` is then good to ~5%.
pub const UNBIASED_SKEW_ROOT_N: f64 = 0.05;

// --- Unbiasedness and consistency (tests/consistency.rs) ---

/// Window-integral identities: the stratified Monte Carlo estimate may differ from the
/// primitive-side integral by this many estimated standard errors (a sum of ≥ 2.6e5
/// independent cell terms, so close to normal; 5σ makes a false failure ~6e-7 per check).
pub const CONSISTENCY_MC_SIGMAS: f64 = 5.0;
/// The estimated relative standard error of a window integral must be at most this, so
/// that 5σ is ≤ 1%: a Jacobian or normalisation off by 1% cannot pass.
pub const CONSISTENCY_MC_RESOLUTION: f64 = 2e-3;
/// Target of each double-exponential quadrature, relative to `(b − a) max|f|`: on these
/// entire integrands the rule stops at its 100-point level with ≤ 2e-13 relative error
/// up to optical depth 30 (checked against closed forms); a smaller target only forces
/// the 388-point level, no more accurate (rounding), at 4× the cost per dimension.
pub const CONSISTENCY_DE_TARGET: f64 = 1e-13;
/// Relative error allowed of a primitive-side reference (nested DE, Gauss–Legendre
/// self-checks): three nested levels of ≤ 2e-13 each plus summation rounding, ×10; far
/// below the Monte Carlo bound it is added to.
pub const CONSISTENCY_REFERENCE_REL: f64 = 1e-11;
/// Fitted log–log order of a bias against the predicted kernel order: the next term of
/// the expansion (relative `O(r²)` to the leading one, measured ≤ 0.3% at the largest
/// radius) tilts the least-squares slope by < 0.01 (measured ≤ 6e-4); 0.1 still
/// separates orders 1, 2 and 3.
pub const CONSISTENCY_ORDER_MARGIN: f64 = 0.1;
/// Bias at the smallest radius against the hand-derived leading term `(μ₂/2) Δρ`: the
/// neglected `O(r⁴)` term is `(r_min/ℓ)²` ≲ 1e-4 relative for the density scales `ℓ ≳
/// 0.3` used (measured ≤ 2e-6), and rounding in `E_r − E_0` is ≲ 1e-13 / bias ≲ 5e-6 at
/// the heavy run's smallest radius; ×10 over the sum.
pub const CONSISTENCY_LEADING_COEFF_REL: f64 = 1e-3;
/// Q-B1D's slab chord for an interior ray against `2r/|c|`, in ε times the hit distance
/// `s`: each end is `(±r − h0)/rate` with `h0 ≈ s |c|`, rounded at ~2ε s; measured ≈ 1ε s
/// on the chord length (and so ≈ 1ε s / Δ relative on `qb1d / qb0d`); ×4 over the
/// linear worst case of the two ends.
pub const CONSISTENCY_QB1D_CHORD_ULPS: f64 = 8.0;

// --- Stiff and extreme cases (verify accuracy table) ---
//
// These bounds live in one table of their own, in the verify crate:
// `verify/src/accuracy/bounds.rs` (one line per kernel and output, each with its
// reason), checked by `verify/tests/accuracy.rs` and printed with the table by
// `cargo run --release -p photon-verify -- accuracy`. They are in units of ε on the
// maximum over each regime's inputs, against a 256-bit oracle, by the row's measure
// (`rel`, or `cond`: error relative to the condition-scaled magnitude). In short:
// 2 ε for Tr, the jacobians, the box kernel and sample_free_flight; 4 ε for the chord
// integrals, sample_chord, Henyey–Greenstein value/sampling (8 ε for 1 − cos formed
// as sin²/(1 + cos)), the Epanechnikov kernel and every chord, hit and closest-approach
// routine; 8 ε for the estimator values (qb0d, qb1d, bb1d, pb3d, vb). They are not
// repeated here as constants, so that there is one place to change them.

// --- Fuzz invariants (fuzz/src/checks.rs, replayed by tests/fuzz_replay.rs) ---

/// Error bound of a primitive coordinate (plane/volume coordinate, distance to a
/// centre or axis) computed by the routine and by the fuzz predicate, in ε times the
/// conditioning-scaled size of the point (`checks::coord_tol`): each route is a few
/// cross and dot products (≤ 8 roundings of the largest term each) plus the rounding
/// of `o − p` and `o + s w`; 64 covers both routes with a factor ~4 to spare.
pub const FUZZ_COORD_ULPS: f64 = 64.0;
/// Half-width, in ε, of the band around `DEGENERACY_THRESHOLD` where a constructor may
/// answer either way: the normalised cross product or determinant carries an absolute
/// error of ≤ 6ε in either route (cross product 2ε|a||b|, dot product 3ε, norms 1ε).
pub const FUZZ_DEGENERACY_BAND_ULPS: f64 = 16.0;
/// Below this magnitude (lengths, radii, products of lengths, a point's offset) the
/// squares that `length()` forms underflow (1e-150² = 1e-300 is the last decade with
/// full precision), so norms, normals and the predicate lose their meaning: there the
/// fuzz checks assert only totality (no NaN, no panic, chord inside the segment).
pub const FUZZ_MIN_MAGNITUDE: f64 = 1e-150;
/// Above this magnitude the same squares overflow: only totality is asserted.
pub const FUZZ_MAX_MAGNITUDE: f64 = 1e150;
/// An estimator's value against the fuzz checks' independent formula, relative, in ε
/// times `1 + Σ |exponent terms|` (`checks::value_rel`): ≤ 10 products and quotients,
/// `exp` (1 ulp plus the exponent's absolute error, which the exponent terms carry)
/// and the chord integral's `expm1` route against a series or exponential difference
/// (≤ 4ε); 64 leaves a factor ~3. Conditioning terms (Jacobian ε/sin, coordinates ×
/// decays) are added on top by the check.
pub const FUZZ_VALUE_ULPS: f64 = 64.0;
/// The fuzz value checks apply only where every factor of an estimator's value is 0 or
/// within this factor of 1, so a product of up to three stays in the normal f64 range
/// whatever order either route multiplies in (outside it only totality is asserted).
pub const FUZZ_FACTOR_MAGNITUDE: f64 = 1e100;
/// The fuzz value checks compare values only where their relative error bound
/// (`checks::value_rel` plus conditioning terms) is at most this: beyond it the
/// exponent's uncertainty makes the value ill-conditioned (a factor `e^{δE}`, not
/// `1 + δE`), and only finiteness and sign are asserted.
pub const FUZZ_VALUE_MAX_REL: f64 = 1e-3;

// --- Renderer integration (verify/tests/render.rs) ---

/// Two renders of the same light agree if `|m_a − m_b| < 5 √(se_a² + se_b²)`, each `m`
/// a mean of independent pass statistics (image or region means of ≥ 4 pixels, or of
/// 256 stratified camera rays): a normal tail of 5.7e-7 per comparison; with standard
/// errors estimated from ≥ 32 passes the Student tail is ≤ 2.2e-5. Valid only where
/// the pass statistic has a finite variance: `pt` with a medium reaching the light
/// has none (see the file), so those scenes are fenced.
pub const RENDER_SIGMA: f64 = 5.0;
/// The two quadrature routes of the single-scattering closed form (θ substitution, and
/// geometric pieces in `s`) against each other, relative: each DE piece reaches ~1e-15
/// and ≤ 60 pieces are summed; 1e-10 leaves a wide margin and is still 1e7 times
/// below the Monte Carlo errors it serves as the exact value for.
pub const RENDER_CLOSED_FORM_ROUTES_REL: f64 = 1e-10;

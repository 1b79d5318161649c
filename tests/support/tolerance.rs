//! Every tolerance of the test suite, in one table, each with its reason.
//!
//! Relative tolerances are in units of f64 ε (`f64::EPSILON`, 2.2e-16) where the
//! comparison is against an exact or higher-precision value; statistical bounds are in
//! standard errors. A test that needs a new tolerance adds a line here, never a literal
//! at the call site.

/// f64 machine epsilon, the unit of the table.
pub const EPS: f64 = f64::EPSILON;

// --- Closed forms against quadrature (tests/quadrature.rs) ---

// --- Samplers (tests/samplers.rs) ---

// --- Unbiasedness and consistency (tests/unbiased.rs) ---

// --- Stiff and extreme cases (verify accuracy table) ---

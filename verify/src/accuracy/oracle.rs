//! The oracle's numbers: `astro-float` values at [`PRECISION`] bits, each carrying its
//! first-order sensitivities to the f64 inputs.
//!
//! An [`R`] is a multiple-precision value `v` plus, for every input `x_i` of the
//! kernel under test, the derivative `∂v/∂x_i` (forward-mode differentiation; the
//! tangents are plain f64, they only need two or three digits). From them
//! [`sensitivity`] forms the first-order change of `v` when every input moves by a
//! relative 1 — the condition-scaled magnitude of [`measure`](super::measure).
//!
//! Inputs enter exactly (`f64 → BigFloat` is exact at any precision ≥ 53 bits, see
//! [`big_from_f64`]); every operation rounds to nearest at the working precision. At 256 bits a textbook
//! formula can lose 150 bits to cancellation and still be exact to far below an f64
//! ulp, which is why the oracle may use the naive formulas the kernels avoid.

use std::cell::{Cell, RefCell};
use std::cmp::Ordering;
use std::ops::{Add, Div, Mul, Neg, Sub};

use astro_float::{BigFloat, Consts, RoundingMode, Sign};

/// The working precision in bits (four 64-bit words).
pub const PRECISION: usize = 256;

/// The most inputs a kernel under test may have (the photon-volume estimator has 32).
pub const MAX_INPUTS: usize = 40;

const RM: RoundingMode = RoundingMode::ToEven;

thread_local! {
    static PREC: Cell<usize> = const { Cell::new(PRECISION) };
    static CONSTS: RefCell<Consts> =
        RefCell::new(Consts::new().expect("astro-float constants cache"));
}

/// The precision in force on this thread.
#[must_use]
pub fn precision() -> usize {
    PREC.with(Cell::get)
}

/// Runs `f` with the oracle at `bits` of precision on this thread (used to check the
/// oracle against itself at a higher precision).
pub fn with_precision<T>(bits: usize, f: impl FnOnce() -> T) -> T {
    let old = PREC.with(|p| p.replace(bits));
    let out = f();
    PREC.with(|p| p.set(old));
    out
}

/// A multiple-precision value with its input sensitivities.
#[derive(Clone, Debug)]
pub struct R {
    v: BigFloat,
    /// `v` rounded to f64 (cached: the tangent rules use it).
    f: f64,
    /// `∂v/∂x_i` for each input `i`.
    d: [f64; MAX_INPUTS],
}

/// The exact value of an f64. (`BigFloat::from_f64` of astro-float 0.9.6 is off by a
/// factor of 2 for subnormal f64s, so those go through a normal number, scaled by an
/// exact power of two.)
#[must_use]
pub fn big_from_f64(x: f64, p: usize) -> BigFloat {
    if x != 0.0 && x.abs() < f64::MIN_POSITIVE {
        let mut b = BigFloat::from_f64(x * 2f64.powi(64), p);
        if let Some(e) = b.exponent() {
            b.set_exponent(e - 64);
        }
        b
    } else {
        BigFloat::from_f64(x, p)
    }
}

/// The first-order change of `v` when every input moves by a relative 1: normwise per
/// input vector, `Σ_g |x_g| · |∂v/∂x_g|` (Euclidean norms of the input block and of
/// its gradient), which for a scalar input is `|x ∂v/∂x|`. Normwise for vectors
/// because the kernels are rotation invariant: their rounding errors are of size
/// `ε|x|` in every direction, not `ε|x_i|` per component.
///
/// The tangents already carry the factor `|x_g|` (it is the seed of
/// [`R::input`]), so that they stay in range when an input is huge and its
/// derivative tiny; `groups` are the half-open index ranges of the inputs.
#[must_use]
pub fn sensitivity(v: &R, groups: &[(usize, usize)]) -> f64 {
    groups.iter().map(|&(a, b)| norm(&v.d[a..b])).sum()
}

/// The seeds of [`R::input`] for flat inputs: `|x_g|` of each input's group.
#[must_use]
pub fn seeds(x: &[f64], groups: &[(usize, usize)]) -> Vec<f64> {
    let mut s = vec![0.0; x.len()];
    for &(a, b) in groups {
        let n = norm(&x[a..b]);
        s[a..b].iter_mut().for_each(|v| *v = n);
    }
    s
}

/// The f64 nearest below `|x|` in magnitude (truncation of the top 64 mantissa bits,
/// then one rounding): within an f64 ulp, which is all the error statistics need.
#[must_use]
pub fn big_to_f64(x: &BigFloat) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x.is_inf_pos() {
        return f64::INFINITY;
    }
    if x.is_inf_neg() {
        return f64::NEG_INFINITY;
    }
    if x.is_zero() {
        return 0.0;
    }
    let Some((m, _, sign, e, _)) = x.as_raw_parts() else {
        return f64::NAN;
    };
    // Value = 0.m × 2^e with the top word's high bit set: top × 2^(e − 64).
    let top = *m.last().expect("non-zero mantissa") as f64;
    let mag = ldexp(top, i64::from(e) - 64);
    if sign == Sign::Neg { -mag } else { mag }
}

/// `x · 2^n` without intermediate overflow or underflow of the scale factor.
fn ldexp(mut x: f64, mut n: i64) -> f64 {
    while n > 1000 {
        x *= 2f64.powi(1000);
        n -= 1000;
        if x.is_infinite() {
            return x;
        }
    }
    while n < -1000 {
        x *= 2f64.powi(-1000);
        n += 1000;
        if x == 0.0 {
            return x;
        }
    }
    x * 2f64.powi(n as i32)
}

/// The Euclidean norm, scaled so that squares neither underflow nor overflow.
fn norm(v: &[f64]) -> f64 {
    let big = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    big * v.iter().map(|x| (x / big) * (x / big)).sum::<f64>().sqrt()
}

impl R {
    fn from_parts(v: BigFloat, d: [f64; MAX_INPUTS]) -> Self {
        let f = big_to_f64(&v);
        Self { v, f, d }
    }

    /// The exact value of the f64 input number `i`, its tangent seeded with `scale`
    /// (the tangents are then `scale · ∂v/∂x_i`; see [`sensitivity`]).
    #[must_use]
    pub fn input(x: f64, i: usize, scale: f64) -> Self {
        assert!(i < MAX_INPUTS, "more than {MAX_INPUTS} inputs");
        let mut d = [0.0; MAX_INPUTS];
        d[i] = scale;
        Self::from_parts(big_from_f64(x, precision()), d)
    }

    /// An exact constant (no sensitivity).
    #[must_use]
    pub fn c(x: f64) -> Self {
        Self::from_parts(big_from_f64(x, precision()), [0.0; MAX_INPUTS])
    }

    /// π at the working precision.
    #[must_use]
    pub fn pi() -> Self {
        let v = CONSTS.with(|cc| cc.borrow_mut().pi(precision(), RM));
        Self::from_parts(v, [0.0; MAX_INPUTS])
    }

    /// The multiple-precision value.
    #[must_use]
    pub fn value(&self) -> &BigFloat {
        &self.v
    }

    /// The value rounded to f64.
    #[must_use]
    pub fn f64(&self) -> f64 {
        self.f
    }

    fn map_d(&self, k: f64) -> [f64; MAX_INPUTS] {
        self.d.map(|d| d * k)
    }

    /// `√self`, by Newton's iteration from the f64 root (three steps take 53 bits past
    /// 256; `astro-float`'s own root is five times slower). `None` for a negative
    /// argument. The tangent of `√0` is taken as 0 (only reached at exact zeros).
    #[must_use]
    pub fn sqrt(&self) -> Option<Self> {
        if self.v.is_negative() && !self.v.is_zero() {
            return None;
        }
        if self.v.is_zero() {
            return Some(Self::from_parts(self.v.clone(), [0.0; MAX_INPUTS]));
        }
        let p = precision();
        // Scale to an even power of two so that the f64 guess is in range.
        let e = self.v.exponent()?;
        let shift = e - e.rem_euclid(2);
        let mut m = self.v.clone();
        m.set_exponent(e - shift);
        let mut y = BigFloat::from_f64(big_to_f64(&m).sqrt(), p);
        let half = BigFloat::from_f64(0.5, p);
        let steps = 3 + p.saturating_sub(256).div_ceil(256);
        for _ in 0..steps {
            y = y.add(&m.div(&y, p, RM), p, RM).mul(&half, p, RM);
        }
        y.set_exponent(y.exponent()? + shift / 2);
        let k = 0.5 / big_to_f64(&y);
        Some(Self::from_parts(y, self.map_d(k)))
    }

    /// `e^self`.
    #[must_use]
    pub fn exp(&self) -> Self {
        let v = CONSTS.with(|cc| self.v.exp(precision(), RM, &mut cc.borrow_mut()));
        let k = big_to_f64(&v);
        Self::from_parts(v, self.map_d(k))
    }

    /// `ln self`; `None` unless positive.
    #[must_use]
    pub fn ln(&self) -> Option<Self> {
        if !self.v.is_positive() || self.v.is_zero() {
            return None;
        }
        let v = CONSTS.with(|cc| self.v.ln(precision(), RM, &mut cc.borrow_mut()));
        Some(Self::from_parts(v, self.map_d(1.0 / self.f)))
    }

    /// `|self|`.
    #[must_use]
    pub fn abs(&self) -> Self {
        if self.is_negative() {
            -self
        } else {
            self.clone()
        }
    }

    /// Whether the value is exactly 0.
    #[must_use]
    pub fn is_zero(&self) -> bool {
        self.v.is_zero()
    }

    /// Whether the value is below 0.
    #[must_use]
    pub fn is_negative(&self) -> bool {
        self.v.is_negative() && !self.v.is_zero()
    }

    /// The larger of two values (with its tangents).
    #[must_use]
    pub fn max(self, other: Self) -> Self {
        if other > self { other } else { self }
    }

    /// The smaller of two values (with its tangents).
    #[must_use]
    pub fn min(self, other: Self) -> Self {
        if other < self { other } else { self }
    }

    /// The square.
    #[must_use]
    pub fn sq(&self) -> Self {
        self * self
    }
}

impl PartialEq for R {
    fn eq(&self, other: &Self) -> bool {
        self.v.cmp(&other.v) == Some(0)
    }
}

impl PartialOrd for R {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        self.v.cmp(&other.v).map(|c| c.cmp(&0))
    }
}

impl PartialEq<f64> for R {
    fn eq(&self, other: &f64) -> bool {
        *self == R::c(*other)
    }
}

impl PartialOrd<f64> for R {
    fn partial_cmp(&self, other: &f64) -> Option<Ordering> {
        self.partial_cmp(&R::c(*other))
    }
}

fn zip(
    a: &[f64; MAX_INPUTS],
    b: &[f64; MAX_INPUTS],
    f: impl Fn(f64, f64) -> f64,
) -> [f64; MAX_INPUTS] {
    std::array::from_fn(|i| f(a[i], b[i]))
}

impl Add for &R {
    type Output = R;
    fn add(self, o: &R) -> R {
        let p = precision();
        R::from_parts(self.v.add(&o.v, p, RM), zip(&self.d, &o.d, |a, b| a + b))
    }
}

impl Sub for &R {
    type Output = R;
    fn sub(self, o: &R) -> R {
        let p = precision();
        R::from_parts(self.v.sub(&o.v, p, RM), zip(&self.d, &o.d, |a, b| a - b))
    }
}

impl Mul for &R {
    type Output = R;
    fn mul(self, o: &R) -> R {
        let p = precision();
        let (fa, fb) = (self.f, o.f);
        R::from_parts(
            self.v.mul(&o.v, p, RM),
            zip(&self.d, &o.d, |a, b| a * fb + fa * b),
        )
    }
}

impl Div for &R {
    type Output = R;
    fn div(self, o: &R) -> R {
        let p = precision();
        let v = self.v.div(&o.v, p, RM);
        let (q, fb) = (big_to_f64(&v), o.f);
        R::from_parts(v, zip(&self.d, &o.d, |a, b| (a - q * b) / fb))
    }
}

impl Neg for &R {
    type Output = R;
    fn neg(self) -> R {
        R::from_parts(BigFloat::neg(&self.v), self.map_d(-1.0))
    }
}

impl Neg for R {
    type Output = R;
    fn neg(self) -> R {
        -&self
    }
}

macro_rules! forward_binop {
    ($tr:ident, $m:ident) => {
        impl $tr<R> for R {
            type Output = R;
            fn $m(self, o: R) -> R {
                (&self).$m(&o)
            }
        }
        impl $tr<&R> for R {
            type Output = R;
            fn $m(self, o: &R) -> R {
                (&self).$m(o)
            }
        }
        impl $tr<R> for &R {
            type Output = R;
            fn $m(self, o: R) -> R {
                self.$m(&o)
            }
        }
        impl $tr<f64> for &R {
            type Output = R;
            fn $m(self, o: f64) -> R {
                self.$m(&R::c(o))
            }
        }
        impl $tr<f64> for R {
            type Output = R;
            fn $m(self, o: f64) -> R {
                (&self).$m(&R::c(o))
            }
        }
        impl $tr<R> for f64 {
            type Output = R;
            fn $m(self, o: R) -> R {
                R::c(self).$m(&o)
            }
        }
        impl $tr<&R> for f64 {
            type Output = R;
            fn $m(self, o: &R) -> R {
                R::c(self).$m(o)
            }
        }
    };
}
forward_binop!(Add, add);
forward_binop!(Sub, sub);
forward_binop!(Mul, mul);
forward_binop!(Div, div);

/// A vector of three oracle numbers.
#[derive(Clone, Debug)]
pub struct V3 {
    /// Components.
    pub x: R,
    /// Components.
    pub y: R,
    /// Components.
    pub z: R,
}

impl V3 {
    /// A vector from components.
    #[must_use]
    pub fn new(x: R, y: R, z: R) -> Self {
        Self { x, y, z }
    }

    /// The dot product.
    #[must_use]
    pub fn dot(&self, o: &V3) -> R {
        &self.x * &o.x + &self.y * &o.y + &self.z * &o.z
    }

    /// The cross product.
    #[must_use]
    pub fn cross(&self, o: &V3) -> V3 {
        V3::new(
            &self.y * &o.z - &self.z * &o.y,
            &self.z * &o.x - &self.x * &o.z,
            &self.x * &o.y - &self.y * &o.x,
        )
    }

    /// `|v|²`.
    #[must_use]
    pub fn length_squared(&self) -> R {
        self.dot(self)
    }

    /// `|v|`.
    #[must_use]
    pub fn length(&self) -> R {
        self.length_squared()
            .sqrt()
            .expect("a sum of squares is non-negative")
    }

    /// `v · k`.
    #[must_use]
    pub fn scale(&self, k: &R) -> V3 {
        V3::new(&self.x * k, &self.y * k, &self.z * k)
    }

    /// `v + o`.
    #[must_use]
    pub fn add(&self, o: &V3) -> V3 {
        V3::new(&self.x + &o.x, &self.y + &o.y, &self.z + &o.z)
    }

    /// `v − o`.
    #[must_use]
    pub fn sub(&self, o: &V3) -> V3 {
        V3::new(&self.x - &o.x, &self.y - &o.y, &self.z - &o.z)
    }
}

/// `det[a, b, c] = a · (b × c)`, by the cofactor expansion along `a`.
#[must_use]
pub fn det(a: &V3, b: &V3, c: &V3) -> R {
    a.dot(&b.cross(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversion_round_trips() {
        for x in [
            1.0,
            -2.5,
            1e-300,
            3e300,
            0.1,
            -7.0e-310,
            f64::MIN_POSITIVE,
            5e-324,
        ] {
            assert_eq!(big_to_f64(&big_from_f64(x, PRECISION)), x, "{x:e}");
        }
    }

    #[test]
    fn subnormals_enter_exactly() {
        // Independent route: the integer significand of a subnormal is its bit
        // pattern, and x = bits · 2⁻¹⁰⁷⁴.
        let x = f64::from_bits(0x25_991b);
        let b = big_from_f64(x, PRECISION);
        let two = BigFloat::from_f64(2.0, PRECISION);
        let scaled = b.mul(&two.powi(1074, PRECISION, RM), PRECISION, RM);
        assert_eq!(big_to_f64(&scaled), 0x25_991b as f64);
    }

    #[test]
    fn elementary_functions_agree_with_f64() {
        // Independent route: std's correctly-rounded-or-nearly f64 functions, which
        // agree with the exact value to an ulp or two at these ordinary arguments.
        for x in [0.3, 2.0, 17.0, 1e-5, 123.456] {
            let r = R::c(x);
            let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * b.abs();
            assert!(close(r.sqrt().unwrap().f64(), x.sqrt()), "sqrt {x}");
            assert!(close(r.exp().f64(), x.exp()), "exp {x}");
            assert!(close(r.ln().unwrap().f64(), x.ln()), "ln {x}");
            assert!(close((-&r).exp().f64(), (-x).exp()), "exp -{x}");
        }
        assert!((R::pi().f64() - std::f64::consts::PI).abs() < 1e-15);
    }

    #[test]
    fn tangents_follow_the_chain_rule() {
        // f(x, y) = x² y / (1 + y): x ∂f/∂x = 2f, y ∂f/∂y = f / (1 + y).
        let (x, y) = (R::input(1.5, 0, 1.5), R::input(0.25, 1, 0.25));
        let f = &x.sq() * &y / (1.0 + &y);
        let fv = 1.5 * 1.5 * 0.25 / 1.25;
        assert!((f.d[0] - 2.0 * fv).abs() < 1e-15);
        assert!((f.d[1] - fv / 1.25).abs() < 1e-15);
        let s = sensitivity(&f, &[(0, 1), (1, 2)]);
        assert!((s - (2.0 * fv + fv / 1.25)).abs() < 1e-15);
    }

    #[test]
    fn vector_sensitivity_is_normwise() {
        // f = v·e_x for v = (3, 4, 0): componentwise 3, normwise |v| |e_x| = 5.
        let x = [3.0, 4.0, 0.0];
        let g = [(0, 3)];
        let k = seeds(&x, &g);
        assert_eq!(k, vec![5.0; 3]);
        let v = V3::new(
            R::input(3.0, 0, k[0]),
            R::input(4.0, 1, k[1]),
            R::input(0.0, 2, k[2]),
        );
        let f = v.dot(&V3::new(R::c(1.0), R::c(0.0), R::c(0.0)));
        assert_eq!(sensitivity(&f, &g), 5.0);
    }
}

//! Two `f64` lanes computed together: the plane coordinates `α` and `β` of the slab
//! chord, which see the same operations at every step, and pairs of independent
//! quotients and square roots. On x86-64 with SSE2 (the baseline of every target but
//! the soft-float ones) a pair is one SSE2 register, so each step is one instruction
//! for both lanes instead of two, with no shuffles to gather them (LLVM's own pairing
//! of the scalar code moves lanes between registers at nearly every step). Elsewhere
//! it is a plain array, lane by lane.
//!
//! Every operation is the IEEE operation on each lane, so a lane's result is bit for
//! bit what the scalar code gives; `min_or_second` and `max_or_second` keep their
//! scalar meaning (`minpd` and `maxpd` return the second operand when either is NaN).

/// `+ − × ÷` for `Pair`, each `|a, b| body` on the two operands.
macro_rules! lane_ops {
    ($($trait:ident $method:ident |$a:ident, $b:ident| $body:expr;)*) => {$(
        impl core::ops::$trait for Pair {
            type Output = Self;
            #[inline(always)]
            fn $method(self, $b: Self) -> Self {
                let $a = self;
                $body
            }
        }
    )*};
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod sse2 {
    use core::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_cmpnle_pd, _mm_cvtsd_f64, _mm_div_pd, _mm_loadu_pd, _mm_max_pd,
        _mm_min_pd, _mm_movemask_pd, _mm_mul_pd, _mm_or_pd, _mm_set_pd, _mm_set1_pd, _mm_sqrt_pd,
        _mm_sub_pd, _mm_unpackhi_pd,
    };

    /// Two lanes in one SSE2 register.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Pair(__m128d);

    // SAFETY (every block below): this module is built only where the target enables
    // SSE2, and the one load reads exactly the two elements of the array it is given.
    #[allow(unused_unsafe)]
    impl Pair {
        /// `(a, b)`.
        #[inline(always)]
        pub(crate) fn new(a: f64, b: f64) -> Self {
            unsafe { Self(_mm_set_pd(b, a)) }
        }

        /// `(x, x)`.
        #[inline(always)]
        pub(crate) fn splat(x: f64) -> Self {
            unsafe { Self(_mm_set1_pd(x)) }
        }

        /// The two elements of `v`, in one load.
        #[inline(always)]
        pub(crate) fn load(v: &[f64; 2]) -> Self {
            unsafe { Self(_mm_loadu_pd(v.as_ptr())) }
        }

        /// The lanes as an array.
        #[inline(always)]
        pub(crate) fn lanes(self) -> [f64; 2] {
            unsafe {
                [
                    _mm_cvtsd_f64(self.0),
                    _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)),
                ]
            }
        }

        /// `if a < b { a } else { b }` in each lane (`minpd`).
        #[inline(always)]
        pub(crate) fn min_or_second(self, other: Self) -> Self {
            unsafe { Self(_mm_min_pd(self.0, other.0)) }
        }

        /// `if a > b { a } else { b }` in each lane (`maxpd`).
        #[inline(always)]
        pub(crate) fn max_or_second(self, other: Self) -> Self {
            unsafe { Self(_mm_max_pd(self.0, other.0)) }
        }

        /// `√x` in each lane (`sqrtpd`, correctly rounded).
        #[inline(always)]
        #[cfg_attr(not(feature = "planes"), allow(dead_code))]
        pub(crate) fn sqrt(self) -> Self {
            unsafe { Self(_mm_sqrt_pd(self.0)) }
        }

        /// Whether `lo ≤ x ≤ hi` in both lanes (false where a lane is NaN): two
        /// compares, one mask and one integer test (of the lanes that fail, which
        /// LLVM tests more cheaply than that both pass).
        #[inline(always)]
        pub(crate) fn all_within(self, lo: f64, hi: f64) -> bool {
            unsafe {
                let not_above = _mm_cmpnle_pd(_mm_set1_pd(lo), self.0);
                let not_below = _mm_cmpnle_pd(self.0, _mm_set1_pd(hi));
                _mm_movemask_pd(_mm_or_pd(not_above, not_below)) == 0
            }
        }
    }

    // SAFETY (each body): built only where the target enables SSE2.
    lane_ops! {
        Add add |a, b| unsafe { Self(_mm_add_pd(a.0, b.0)) };
        Sub sub |a, b| unsafe { Self(_mm_sub_pd(a.0, b.0)) };
        Mul mul |a, b| unsafe { Self(_mm_mul_pd(a.0, b.0)) };
        Div div |a, b| unsafe { Self(_mm_div_pd(a.0, b.0)) };
    }
}

// Built for the tests on x86-64 too, so that they check it there.
#[cfg(any(test, not(all(target_arch = "x86_64", target_feature = "sse2"))))]
mod lanes {
    /// Two lanes as an array.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Pair([f64; 2]);

    impl Pair {
        /// `(a, b)`.
        #[inline(always)]
        pub(crate) fn new(a: f64, b: f64) -> Self {
            Self([a, b])
        }

        /// `(x, x)`.
        #[inline(always)]
        pub(crate) fn splat(x: f64) -> Self {
            Self([x, x])
        }

        /// The two elements of `v`.
        #[inline(always)]
        pub(crate) fn load(v: &[f64; 2]) -> Self {
            Self(*v)
        }

        /// The lanes as an array.
        #[inline(always)]
        pub(crate) fn lanes(self) -> [f64; 2] {
            self.0
        }

        /// [`math::min_or_second`](crate::math::min_or_second) in each lane.
        #[inline(always)]
        pub(crate) fn min_or_second(self, other: Self) -> Self {
            let ([a, b], [c, d]) = (self.0, other.0);
            Self([
                crate::math::min_or_second(a, c),
                crate::math::min_or_second(b, d),
            ])
        }

        /// [`math::max_or_second`](crate::math::max_or_second) in each lane.
        #[inline(always)]
        pub(crate) fn max_or_second(self, other: Self) -> Self {
            let ([a, b], [c, d]) = (self.0, other.0);
            Self([
                crate::math::max_or_second(a, c),
                crate::math::max_or_second(b, d),
            ])
        }

        /// `√x` in each lane.
        #[inline(always)]
        #[cfg_attr(not(feature = "planes"), allow(dead_code))]
        pub(crate) fn sqrt(self) -> Self {
            Self(self.0.map(crate::math::sqrt))
        }

        /// Whether `lo ≤ x ≤ hi` in both lanes (false where a lane is NaN).
        #[inline(always)]
        pub(crate) fn all_within(self, lo: f64, hi: f64) -> bool {
            self.0.iter().all(|x| lo <= *x && *x <= hi)
        }
    }

    lane_ops! {
        Add add |a, b| Self([a.0[0] + b.0[0], a.0[1] + b.0[1]]);
        Sub sub |a, b| Self([a.0[0] - b.0[0], a.0[1] - b.0[1]]);
        Mul mul |a, b| Self([a.0[0] * b.0[0], a.0[1] * b.0[1]]);
        Div div |a, b| Self([a.0[0] / b.0[0], a.0[1] / b.0[1]]);
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
pub(crate) use sse2::Pair;

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
pub(crate) use lanes::Pair;

/// `[a₀ / b₀, a₁ / b₁]` by one paired division (`divpd`), each correctly rounded.
#[inline(always)]
#[cfg_attr(not(feature = "planes"), allow(dead_code))]
pub(crate) fn quotients(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    (Pair::load(&a) / Pair::load(&b)).lanes()
}

#[cfg(test)]
mod tests {
    /// The same checks for each implementation: the one in use and the lane-by-lane
    /// one (which other targets use).
    macro_rules! pair_tests {
        ($name:ident, $pair:path) => {
            mod $name {
                use $pair as Pair;

                #[test]
                fn lanes_follow_the_scalar_operations() {
                    // Expected values: the scalar IEEE operations, lane by lane.
                    let (a, b) = (Pair::new(1.5, -0.1), Pair::new(0.3, 7.0));
                    assert_eq!((a + b).lanes(), [1.5 + 0.3, -0.1 + 7.0]);
                    assert_eq!((a - b).lanes(), [1.5 - 0.3, -0.1 - 7.0]);
                    assert_eq!((a * b).lanes(), [1.5 * 0.3, -0.1 * 7.0]);
                    assert_eq!((a / b).lanes(), [1.5 / 0.3, -0.1 / 7.0]);
                    assert_eq!(Pair::load(&[2.0, 3.0]).lanes(), [2.0, 3.0]);
                    assert_eq!(Pair::splat(4.0).lanes(), [4.0, 4.0]);
                    assert_eq!(Pair::new(2.0, 0.25).sqrt().lanes(), [2.0_f64.sqrt(), 0.5]);
                }

                #[test]
                fn min_and_max_return_the_second_operand_for_nan() {
                    let nan = Pair::new(f64::NAN, 1.0);
                    let other = Pair::new(2.0, f64::NAN);
                    let min = nan.min_or_second(other).lanes();
                    let max = nan.max_or_second(other).lanes();
                    assert_eq!(min[0], 2.0);
                    assert!(min[1].is_nan());
                    assert_eq!(max[0], 2.0);
                    assert!(max[1].is_nan());
                    let (a, b) = (Pair::new(1.0, 5.0), Pair::new(3.0, 4.0));
                    assert_eq!(a.min_or_second(b).lanes(), [1.0, 4.0]);
                    assert_eq!(a.max_or_second(b).lanes(), [3.0, 5.0]);
                    // Equal operands of either sign: the second.
                    let (zero, neg) = (Pair::splat(0.0), Pair::splat(-0.0));
                    assert!(zero.min_or_second(neg).lanes()[0].is_sign_negative());
                    assert!(neg.max_or_second(zero).lanes()[1].is_sign_positive());
                }

                #[test]
                fn all_within_needs_both_lanes_inside_the_closed_range() {
                    assert!(Pair::new(0.0, 1.0).all_within(0.0, 1.0));
                    assert!(!Pair::new(0.0, 1.0 + f64::EPSILON).all_within(0.0, 1.0));
                    assert!(!Pair::new(-f64::MIN_POSITIVE, 0.5).all_within(0.0, 1.0));
                    assert!(!Pair::new(0.5, f64::NAN).all_within(0.0, 1.0));
                    let everything = (f64::NEG_INFINITY, f64::INFINITY);
                    assert!(!Pair::new(f64::NAN, 0.5).all_within(everything.0, everything.1));
                    assert!(Pair::new(f64::INFINITY, 0.5).all_within(everything.0, everything.1));
                }
            }
        };
    }

    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    pair_tests!(sse2, super::super::sse2::Pair);
    pair_tests!(lanes, super::super::lanes::Pair);
}

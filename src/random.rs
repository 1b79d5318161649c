//! Uniform numbers from a [`rand_core::Rng`], for callers without a sampler of their own.

use rand_core::Rng;

/// A uniform number in `[0, 1)` from the top 53 bits of `next_u64`: every value is a
/// multiple of `2^-53`, so `1.0` is never returned and every `[0, 1)` check in the
/// crate accepts it.
///
/// ```
/// use photon_kernels::random::uniform;
/// let mut rng = rand_pcg::Pcg64Mcg::new(7);
/// let u = uniform(&mut rng);
/// assert!((0.0..1.0).contains(&u));
/// ```
#[inline]
#[must_use]
pub fn uniform<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

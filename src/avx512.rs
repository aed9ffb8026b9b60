//! What the AVX-512 loops (`forces::wide`, `neighbours::wide`, the
//! integrator's `kick_drift`) share: the run-time check, and eight beads'
//! positions and minimum-image separations in lanes. Every operation is the
//! IEEE operation of the scalar code, so lanes give the scalar bits.

use crate::model::Domain;
use glam::DVec2;
use std::arch::x86_64::*;

/// Whether the CPU has AVX-512F, AVX-512VL and BMI2 (checked once by the
/// standard library, then a load).
#[inline]
pub fn available() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512vl")
        && std::arch::is_x86_feature_detected!("bmi2")
}

/// `x` and `y` of the beads `idx` from a flat `[x0, y0, x1, y1, …]` array
/// (masked lanes are zero).
///
/// # Safety
/// The CPU must have AVX-512F; every unmasked index `i` must be a bead
/// index, so that `2i + 1 < v.len()`.
#[inline]
#[target_feature(enable = "avx512f")]
pub unsafe fn gather_xy(v: *const f64, mask: __mmask8, idx: __m256i) -> (__m512d, __m512d) {
    let i2 = _mm256_slli_epi32::<1>(idx);
    let z = _mm512_setzero_pd();
    // SAFETY: by the caller's contract.
    unsafe {
        (
            _mm512_mask_i32gather_pd::<8>(z, mask, i2, v),
            _mm512_mask_i32gather_pd::<8>(z, mask, i2, v.add(1)),
        )
    }
}

/// The separations `(dx, dy)` of eight pairs by minimum image
/// ([`Domain::delta`]): unchanged unless the box is periodic and a lane of
/// `mask` is more than half a side apart, in which case every lane is
/// folded by `Domain::delta` itself (a rare path: pairs across the box).
///
/// # Safety
/// The CPU must have AVX-512F (a caller not compiled for it must check
/// [`available`] and call this in an `unsafe` block).
#[inline]
#[target_feature(enable = "avx512f")]
pub fn min_image(domain: &Domain, mask: __mmask8, dx: __m512d, dy: __m512d) -> (__m512d, __m512d) {
    if !domain.periodic() {
        return (dx, dy);
    }
    let half = 0.5 * domain.size;
    let far = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(_mm512_abs_pd(dx), _mm512_set1_pd(half.x))
        | _mm512_cmp_pd_mask::<_CMP_GT_OQ>(_mm512_abs_pd(dy), _mm512_set1_pd(half.y));
    if far & mask == 0 {
        return (dx, dy);
    }
    let (mut ax, mut ay) = ([0.0f64; 8], [0.0f64; 8]);
    // SAFETY: the arrays hold 8 values each.
    unsafe {
        _mm512_storeu_pd(ax.as_mut_ptr(), dx);
        _mm512_storeu_pd(ay.as_mut_ptr(), dy);
    }
    for l in 0..8 {
        // `d − 0 = d` exactly, so this is `delta` of the pair.
        let d = domain.delta(DVec2::new(ax[l], ay[l]), DVec2::ZERO);
        (ax[l], ay[l]) = (d.x, d.y);
    }
    // SAFETY: as above.
    unsafe { (_mm512_loadu_pd(ax.as_ptr()), _mm512_loadu_pd(ay.as_ptr())) }
}

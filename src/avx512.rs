//! What the AVX-512 loops (`forces::wide`, `neighbours::wide`, the
//! integrator's `kick_drift`) share: the run-time check, and eight beads'
//! positions and minimum-image separations in lanes. Every operation is the
//! IEEE operation of the scalar code, so lanes give the scalar bits.

use crate::model::Domain;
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

/// The separations `(dx, dy)` of eight pairs by minimum image: the
/// arithmetic of [`Domain::delta`] in lanes, so its bits. A lane more than
/// half a side apart (a pair across a periodic box's boundary) is folded by
/// `d − L round(d / L)`, with `round` (half away from zero) built from a
/// truncation; the other lanes are unchanged.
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
    let (lx, ly) = (_mm512_set1_pd(domain.size.x), _mm512_set1_pd(domain.size.y));
    let far_x = mask
        & _mm512_cmp_pd_mask::<_CMP_GT_OQ>(_mm512_abs_pd(dx), _mm512_set1_pd(0.5 * domain.size.x));
    let far_y = mask
        & _mm512_cmp_pd_mask::<_CMP_GT_OQ>(_mm512_abs_pd(dy), _mm512_set1_pd(0.5 * domain.size.y));
    if far_x | far_y == 0 {
        return (dx, dy);
    }
    let fold = |far: __mmask8, d: __m512d, l: __m512d| {
        if far == 0 {
            return d;
        }
        let q = _mm512_div_pd(d, l);
        _mm512_mask_sub_pd(d, far, d, _mm512_mul_pd(l, round_half_away(q)))
    };
    (fold(far_x, dx, lx), fold(far_y, dy, ly))
}

/// `f64::round` in lanes (nearest integer, halves away from zero): the
/// truncation `t`, plus `±1` where `|q − t| ≥ 0.5` (`q − t` is exact).
#[inline]
#[target_feature(enable = "avx512f")]
fn round_half_away(q: __m512d) -> __m512d {
    let t = _mm512_roundscale_pd::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(q);
    let up =
        _mm512_cmp_pd_mask::<_CMP_GE_OQ>(_mm512_abs_pd(_mm512_sub_pd(q, t)), _mm512_set1_pd(0.5));
    let sign = _mm512_castsi512_pd(_mm512_and_si512(
        _mm512_castpd_si512(q),
        _mm512_set1_epi64(i64::MIN),
    ));
    let one = _mm512_castsi512_pd(_mm512_or_si512(
        _mm512_castpd_si512(_mm512_set1_pd(1.0)),
        _mm512_castpd_si512(sign),
    ));
    _mm512_mask_add_pd(t, up, t, one)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DomainKind;

    #[test]
    fn lanes_fold_as_delta() {
        if !available() {
            return;
        }
        let mut domain = Domain {
            kind: DomainKind::Periodic,
            size: glam::DVec2::new(7.5, 3.0),
            wall_stiffness: 0.0,
            wall_range: 0.0,
        };
        // Near and across the boundary, exact halves and multiples of a
        // side, both signs, far beyond one side, and zero.
        let xs = [
            0.1, -0.2, 3.74, 3.76, -3.76, 7.4, -7.49, 3.75, -3.75, 11.25, -11.25, 15.0, 22.6, -1e3,
            0.0, -0.0, 1.5, -1.5, 4.5, -4.5, 2.9, -2.9, 6.0, 1e-300, 18.75, -18.75, 7.5, -7.5,
            37.5, -4.5, 1.2,
        ];
        for kind in [DomainKind::Periodic, DomainKind::Open] {
            domain.kind = kind;
            for c in xs.chunks(8) {
                let mut dx = [0.0f64; 8];
                let mut dy = [0.0f64; 8];
                for (l, &x) in c.iter().enumerate() {
                    dx[l] = x;
                    dy[l] = xs[(l * 5 + 3) % xs.len()];
                }
                let (mut gx, mut gy) = ([0.0f64; 8], [0.0f64; 8]);
                // SAFETY: AVX-512F is available (checked); arrays of 8.
                unsafe {
                    let (a, b) = min_image(
                        &domain,
                        0xff,
                        _mm512_loadu_pd(dx.as_ptr()),
                        _mm512_loadu_pd(dy.as_ptr()),
                    );
                    _mm512_storeu_pd(gx.as_mut_ptr(), a);
                    _mm512_storeu_pd(gy.as_mut_ptr(), b);
                }
                for l in 0..8 {
                    let d = domain.delta(glam::DVec2::new(dx[l], dy[l]), glam::DVec2::ZERO);
                    assert_eq!(
                        (gx[l].to_bits(), gy[l].to_bits()),
                        (d.x.to_bits(), d.y.to_bits()),
                        "{:?} {} {}",
                        kind,
                        dx[l],
                        dy[l]
                    );
                }
            }
        }
    }
}

//! The gather loop eight beads at a time, with AVX-512.
//!
//! Each of the eight lanes of a vector register holds one bead and performs,
//! for that bead, the IEEE operations of the per-bead formulas in the term
//! files in the same order (no fused multiply-add); the contacts are taken
//! in row order, lane by lane, as the scalar loop takes them. So every bead
//! gets the bits it gets from the scalar loop (`super::tests::
//! eight_lanes_give_the_bits_of_the_scalar_loop`), while eight beads' square
//! roots and divisions are in flight together instead of one.
//!
//! Bonds, pressure, drag, contacts, self-repulsion and friction are
//! computed in the lanes; the optional bond damping, bending, walls and
//! noise are added lane by lane with their scalar formulas, in their place
//! in the sum.

use super::{bending, bonds, noise, walls};
use crate::avx512::{gather_xy, min_image};
use crate::model::{Domain, Model};
use glam::DVec2;
use std::arch::x86_64::*;

/// What the vector loop reads: the model's constants and the raw arrays.
pub(super) struct Eight<'a> {
    /// Positions as `[x0, y0, x1, y1, …]`.
    pub pos: &'a [f64],
    /// Velocities, the same way, when some force reads another bead's
    /// (friction); otherwise empty, and each bead's own velocity comes with
    /// the kick.
    pub vel: &'a [f64],
    pub bead_cell: &'a [u32],
    pub bead_type: &'a [u32],
    pub prev: &'a [u32],
    pub next: &'a [u32],
    pub rings: &'a [std::ops::Range<u32>],
    /// Neighbour rows, entries in use per row, row stride.
    pub list: &'a [u32],
    pub count: &'a [u32],
    pub stride: usize,
    pub types: &'a [crate::model::TypeParams],
    /// Per type pair (`ti·nt + tj`): adhesion stiffness, friction.
    pub adhesion: &'a [f64],
    pub friction: &'a [f64],
    /// The same tables padded to one register, when they fit
    /// ([`small_table`]).
    pub adhesion8: Option<[f64; 8]>,
    pub friction8: Option<[f64; 8]>,
    /// Number of types.
    pub nt: usize,
    pub repulsion_stiffness: f64,
    pub repulsion_range: f64,
    pub adhesion_range: f64,
    pub drag: f64,
    pub rr2: f64,
    pub rc2: f64,
    /// The domain: minimum image, walls.
    pub domain: &'a Domain,
    pub pressure_on: bool,
    pub friction_on: bool,
    /// Bond damping `c` and bending `κ` (0 = off).
    pub bond_damping: f64,
    pub bending: f64,
    /// Whether the domain's walls push.
    pub walls: bool,
    pub noise: Option<Noise<'a>>,
}

/// The noise's key and amplitude.
pub(super) struct Noise<'a> {
    pub seed: u64,
    pub step: u64,
    pub amplitude: f64,
    pub cells: &'a [crate::tissue::Cell],
}

/// Whether the vector loop can take this model and list (row offsets must
/// fit 32-bit gather indices) and the CPU has AVX-512.
pub(super) fn supported(model: &Model, beads: usize, stride: usize) -> bool {
    (beads + 8).saturating_mul(stride.max(2)) < i32::MAX as usize
        && model.types.len() <= u16::MAX as usize
        && model.adhesion.len() == model.types.len().pow(2)
        && model.friction.len() == model.types.len().pow(2)
        && crate::avx512::available()
}

/// Splits `[x0, y0, …, x7, y7]` (two registers) into x and y.
#[inline]
#[target_feature(enable = "avx512f")]
fn split(a: __m512d, b: __m512d) -> (__m512d, __m512d) {
    let ix = _mm512_set_epi64(14, 12, 10, 8, 6, 4, 2, 0);
    let iy = _mm512_set_epi64(15, 13, 11, 9, 7, 5, 3, 1);
    (
        _mm512_permutex2var_pd(a, ix, b),
        _mm512_permutex2var_pd(a, iy, b),
    )
}

/// The inverse of [`split`].
#[inline]
#[target_feature(enable = "avx512f")]
fn join(x: __m512d, y: __m512d) -> (__m512d, __m512d) {
    let lo = _mm512_set_epi64(11, 3, 10, 2, 9, 1, 8, 0);
    let hi = _mm512_set_epi64(15, 7, 14, 6, 13, 5, 12, 4);
    (
        _mm512_permutex2var_pd(x, lo, y),
        _mm512_permutex2var_pd(x, hi, y),
    )
}

/// `x` and `y` of the beads `idx` (each bead's `prev` or `next`), where most
/// are the bead `shift` places along the arrays: one contiguous load, and a
/// gather for the lanes at ring ends only.
///
/// # Safety
/// As [`gather_xy`]; `beads` holds `i0 .. i0 + 8`, all bead indices.
#[inline]
#[target_feature(enable = "avx512f,avx512vl")]
unsafe fn neighbours_along(
    v: &[f64],
    i0: usize,
    shift: isize,
    idx: __m256i,
    beads: __m256i,
) -> (__m512d, __m512d) {
    let first = i0 as isize + shift;
    if first < 0 || (first as usize + 8) * 2 > v.len() {
        // SAFETY: by the caller's contract.
        return unsafe { gather_xy(v.as_ptr(), 0xff, idx) };
    }
    let along = _mm256_add_epi32(beads, _mm256_set1_epi32(shift as i32));
    let odd = _mm256_cmpneq_epi32_mask(idx, along);
    // SAFETY: beads `first .. first + 8` are in bounds (checked above).
    unsafe {
        let p = v.as_ptr().add(2 * first as usize);
        let (x, y) = split(_mm512_loadu_pd(p), _mm512_loadu_pd(p.add(8)));
        if odd == 0 {
            return (x, y);
        }
        let i2 = _mm256_slli_epi32::<1>(idx);
        (
            _mm512_mask_i32gather_pd::<8>(x, odd, i2, v.as_ptr()),
            _mm512_mask_i32gather_pd::<8>(y, odd, i2, v.as_ptr().add(1)),
        )
    }
}

/// `(m ? a : +0.0)`, the scalar `if c { a } else { 0.0 }`.
#[inline]
#[target_feature(enable = "avx512f")]
fn keep(m: __mmask8, a: __m512d) -> __m512d {
    _mm512_maskz_mov_pd(m, a)
}

/// `f(lane, force)` for each lane's force `(fx, fy)`: the terms added bead
/// by bead with their scalar formulas, in their place in the sum.
#[inline]
#[target_feature(enable = "avx512f")]
fn per_lane(fx: __m512d, fy: __m512d, f: impl Fn(usize, DVec2) -> DVec2) -> (__m512d, __m512d) {
    let (mut ax, mut ay) = ([0.0f64; 8], [0.0f64; 8]);
    // SAFETY: the arrays hold 8 values each.
    unsafe {
        _mm512_storeu_pd(ax.as_mut_ptr(), fx);
        _mm512_storeu_pd(ay.as_mut_ptr(), fy);
    }
    for l in 0..8 {
        let g = f(l, DVec2::new(ax[l], ay[l]));
        (ax[l], ay[l]) = (g.x, g.y);
    }
    // SAFETY: as above.
    unsafe { (_mm512_loadu_pd(ax.as_ptr()), _mm512_loadu_pd(ay.as_ptr())) }
}

/// Bead `i` of a flat `[x0, y0, …]` array.
#[inline(always)]
fn at(v: &[f64], i: usize) -> DVec2 {
    DVec2::new(v[2 * i], v[2 * i + 1])
}

/// A type-pair table of at most 8 entries, zero-padded to 8 (for one
/// register); `None` for a longer one.
pub(super) fn small_table(t: &[f64]) -> Option<[f64; 8]> {
    (t.len() <= 8).then(|| {
        let mut a = [0.0f64; 8];
        a[..t.len()].copy_from_slice(t);
        a
    })
}

/// `t[law]` in the lanes of `mask` (zero elsewhere): a permutation of the
/// register copy when the table has one, else a gather.
///
/// # Safety
/// Every unmasked `law` must index `t`.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn table(t: &[f64], reg: Option<__m512d>, mask: __mmask8, law: __m256i) -> __m512d {
    match reg {
        Some(r) => _mm512_maskz_permutexvar_pd(mask, _mm512_cvtepu32_epi64(law), r),
        // SAFETY: by the caller's contract.
        None => unsafe {
            _mm512_mask_i32gather_pd::<8>(_mm512_setzero_pd(), mask, law, t.as_ptr())
        },
    }
}

/// `−a`, lane by lane (the sign bit flipped, as scalar negation).
#[inline]
#[target_feature(enable = "avx512f")]
fn neg(a: __m512d) -> __m512d {
    _mm512_castsi512_pd(_mm512_xor_si512(
        _mm512_castpd_si512(a),
        _mm512_set1_epi64(i64::MIN),
    ))
}

/// Forces, contact forces and (with `kick = Some(h)`) kicked velocities of
/// the beads `i0 .. i0 + 8`, as `[x, y, …]` into `force`, `contact` and
/// `vel_out` (8 beads = 16 values each).
///
/// # Safety
/// The CPU must have AVX-512F and AVX-512VL ([`supported`]); `i0 + 8` must
/// not exceed the bead count; the topology and the rows must be consistent
/// (every index a bead index, every type a type index, every cell a ring).
#[target_feature(enable = "avx512f,avx512vl")]
pub(super) unsafe fn eight(
    e: &Eight,
    i0: usize,
    force: &mut [f64],
    contact: &mut [f64],
    kick: Option<(&mut [f64], f64)>,
) {
    assert!(force.len() == 16 && contact.len() == 16 && (i0 + 8) * 2 <= e.pos.len());
    assert!(e.bead_cell.len() >= i0 + 8 && e.prev.len() >= i0 + 8 && e.next.len() >= i0 + 8);
    assert!(e.bead_type.len() >= i0 + 8 && e.count.len() >= i0 + 8);
    assert!(if kick.is_some() {
        !e.friction_on
    } else {
        e.vel.len() == e.pos.len()
    });
    // SAFETY: bounds of the contiguous loads are asserted above; gathered
    // indices are valid by the caller's contract.
    unsafe {
        let zero = _mm512_setzero_pd();
        let p = e.pos.as_ptr().add(2 * i0);
        let (xi, yi) = split(_mm512_loadu_pd(p), _mm512_loadu_pd(p.add(8)));
        let q = match &kick {
            Some((v, _)) => v.as_ptr(),
            None => e.vel.as_ptr().add(2 * i0),
        };
        let (vxi, vyi) = split(_mm512_loadu_pd(q), _mm512_loadu_pd(q.add(8)));
        let prev = _mm256_loadu_si256(e.prev.as_ptr().add(i0) as *const __m256i);
        let next = _mm256_loadu_si256(e.next.as_ptr().add(i0) as *const __m256i);
        let ti = _mm256_loadu_si256(e.bead_type.as_ptr().add(i0) as *const __m256i);
        let beads = _mm256_add_epi32(
            _mm256_set1_epi32(i0 as i32),
            _mm256_set_epi32(7, 6, 5, 4, 3, 2, 1, 0),
        );
        let (xp, yp) = neighbours_along(e.pos, i0, -1, prev, beads);
        let (xn, yn) = neighbours_along(e.pos, i0, 1, next, beads);
        let (mut kt, mut lt, mut pt) = ([0.0f64; 8], [0.0f64; 8], [0.0f64; 8]);
        for l in 0..8 {
            let tp = &e.types[e.bead_type[i0 + l] as usize];
            (kt[l], lt[l], pt[l]) = (tp.stiffness, tp.rest_length, tp.pressure);
        }
        let k = _mm512_loadu_pd(kt.as_ptr());
        let l0 = _mm512_loadu_pd(lt.as_ptr());

        // Bonds: `spring_force_pair(xp − xi, xn − xi, K, l0)`.
        let (dpx, dpy) = (_mm512_sub_pd(xp, xi), _mm512_sub_pd(yp, yi));
        let (dnx, dny) = (_mm512_sub_pd(xn, xi), _mm512_sub_pd(yn, yi));
        let rp = _mm512_sqrt_pd(_mm512_add_pd(
            _mm512_mul_pd(dpx, dpx),
            _mm512_mul_pd(dpy, dpy),
        ));
        let rn = _mm512_sqrt_pd(_mm512_add_pd(
            _mm512_mul_pd(dnx, dnx),
            _mm512_mul_pd(dny, dny),
        ));
        let sp = _mm512_div_pd(_mm512_mul_pd(k, _mm512_sub_pd(rp, l0)), rp);
        let sn = _mm512_div_pd(_mm512_mul_pd(k, _mm512_sub_pd(rn, l0)), rn);
        let p_ok = _mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(rp, zero);
        let n_ok = _mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(rn, zero);
        let mut fx = _mm512_add_pd(
            keep(p_ok, _mm512_mul_pd(dpx, sp)),
            keep(n_ok, _mm512_mul_pd(dnx, sn)),
        );
        let mut fy = _mm512_add_pd(
            keep(p_ok, _mm512_mul_pd(dpy, sp)),
            keep(n_ok, _mm512_mul_pd(dny, sn)),
        );

        if e.bond_damping != 0.0 {
            (fx, fy) = per_lane(fx, fy, |l, f| {
                let i = i0 + l;
                let (ip, inx) = (e.prev[i] as usize, e.next[i] as usize);
                let (xi, vi) = (at(e.pos, i), at(e.vel, i));
                f + (bonds::damping_force(at(e.pos, ip) - xi, at(e.vel, ip) - vi, e.bond_damping)
                    + bonds::damping_force(
                        at(e.pos, inx) - xi,
                        at(e.vel, inx) - vi,
                        e.bond_damping,
                    ))
            });
        }

        // Pressure: `0.5 P (s_y, −s_x)` with `s = x_next − x_prev`.
        let (sx, sy) = (_mm512_sub_pd(xn, xp), _mm512_sub_pd(yn, yp));
        if e.pressure_on {
            let hp = _mm512_mul_pd(_mm512_set1_pd(0.5), _mm512_loadu_pd(pt.as_ptr()));
            fx = _mm512_add_pd(fx, _mm512_mul_pd(hp, sy));
            fy = _mm512_add_pd(fy, _mm512_mul_pd(hp, neg(sx)));
        }
        if e.bending != 0.0 {
            (fx, fy) = per_lane(fx, fy, |l, f| {
                let i = i0 + l;
                let (ip, inx) = (e.prev[i] as usize, e.next[i] as usize);
                let (ipp, inn) = (e.prev[ip] as usize, e.next[inx] as usize);
                let x = [ipp, ip, i, inx, inn].map(|b| at(e.pos, b));
                f + bending::force(x, e.bending)
            });
        }
        // Drag: `−γ v`.
        let g = _mm512_set1_pd(-e.drag);
        fx = _mm512_add_pd(fx, _mm512_mul_pd(g, vxi));
        fy = _mm512_add_pd(fy, _mm512_mul_pd(g, vyi));

        // Friction tangent: `normalize_or_zero(s)`.
        let (mut tx, mut ty) = (zero, zero);
        if e.friction_on {
            let rcp = _mm512_div_pd(
                _mm512_set1_pd(1.0),
                _mm512_sqrt_pd(_mm512_add_pd(_mm512_mul_pd(sx, sx), _mm512_mul_pd(sy, sy))),
            );
            let finite =
                _mm512_cmp_pd_mask::<_CMP_LT_OQ>(_mm512_abs_pd(rcp), _mm512_set1_pd(f64::INFINITY));
            let ok = finite & _mm512_cmp_pd_mask::<_CMP_GT_OQ>(rcp, zero);
            tx = keep(ok, _mm512_mul_pd(sx, rcp));
            ty = keep(ok, _mm512_mul_pd(sy, rcp));
        }

        // Contacts, in row order.
        // Same ring: `j` in the bead's ring range (rings are contiguous),
        // which is `bead_cell[j] == bead_cell[i]`.
        let (mut starts, mut lens) = ([0u32; 8], [0u32; 8]);
        for l in 0..8 {
            let ring = &e.rings[e.bead_cell[i0 + l] as usize];
            starts[l] = ring.start;
            lens[l] = ring.end - ring.start;
        }
        let ring_start = _mm256_loadu_si256(starts.as_ptr() as *const __m256i);
        let ring_len = _mm256_loadu_si256(lens.as_ptr() as *const __m256i);
        let count = _mm256_loadu_si256(e.count.as_ptr().add(i0) as *const __m256i);
        let row = _mm256_mullo_epi32(beads, _mm256_set1_epi32(e.stride as i32));
        let mut counts = [0u32; 8];
        _mm256_storeu_si256(counts.as_mut_ptr() as *mut __m256i, count);
        let longest = counts.iter().copied().max().unwrap_or(0);
        let (rr2, rc2) = (_mm512_set1_pd(e.rr2), _mm512_set1_pd(e.rc2));
        let (k_r, r_r) = (
            _mm512_set1_pd(e.repulsion_stiffness),
            _mm512_set1_pd(e.repulsion_range),
        );
        let r_a = _mm512_set1_pd(e.adhesion_range);
        let (mut fcx, mut fcy) = (zero, zero);
        let row_law = _mm256_mullo_epi32(ti, _mm256_set1_epi32(e.nt as i32));
        // Up to 8 type pairs (one or two types): the tables in registers.
        let small = match (&e.adhesion8, &e.friction8) {
            (Some(a), Some(f)) => Some((_mm512_loadu_pd(a.as_ptr()), _mm512_loadu_pd(f.as_ptr()))),
            _ => None,
        };
        for t in 0..longest {
            let tv = _mm256_set1_epi32(t as i32);
            let valid = _mm256_cmpgt_epu32_mask(count, tv);
            let j = _mm256_mmask_i32gather_epi32::<4>(
                _mm256_setzero_si256(),
                valid,
                _mm256_add_epi32(row, tv),
                e.list.as_ptr() as *const i32,
            );
            let (xj, yj) = gather_xy(e.pos.as_ptr(), valid, j);
            let (dx, dy) = min_image(
                e.domain,
                valid,
                _mm512_sub_pd(xi, xj),
                _mm512_sub_pd(yi, yj),
            );
            let r2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
            let same = valid & _mm256_cmplt_epu32_mask(_mm256_sub_epi32(j, ring_start), ring_len);
            let cut = _mm512_mask_blend_pd(same, rc2, rr2);
            let near = valid & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(r2, cut);
            if near == 0 {
                continue;
            }
            let other = near & !same;
            // Adhesion stiffness and friction of each lane's pair of types.
            let tj = _mm256_mmask_i32gather_epi32::<4>(
                _mm256_setzero_si256(),
                other,
                j,
                e.bead_type.as_ptr() as *const i32,
            );
            let law = _mm256_add_epi32(row_law, tj);
            let ka = table(e.adhesion, small.map(|t| t.0), other, law);
            let ra = keep(other, r_a);
            let r = _mm512_sqrt_pd(r2);
            let rep = keep(
                _mm512_cmp_pd_mask::<_CMP_LT_OQ>(r, r_r),
                _mm512_mul_pd(k_r, _mm512_sub_pd(r_r, r)),
            );
            let adh = keep(
                _mm512_cmp_pd_mask::<_CMP_LT_OQ>(r, ra),
                _mm512_mul_pd(ka, _mm512_sub_pd(ra, r)),
            );
            let s = _mm512_div_pd(_mm512_sub_pd(_mm512_add_pd(zero, rep), adh), r);
            let r_ok = _mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(r, zero);
            let cx = keep(r_ok, _mm512_mul_pd(dx, s));
            let cy = keep(r_ok, _mm512_mul_pd(dy, s));
            let own = near & same;
            fx = _mm512_mask_add_pd(fx, own, fx, cx);
            fy = _mm512_mask_add_pd(fy, own, fy, cy);
            fcx = _mm512_mask_add_pd(fcx, other, fcx, cx);
            fcy = _mm512_mask_add_pd(fcy, other, fcy, cy);
            if e.friction_on {
                let mu = table(e.friction, small.map(|t| t.1), other, law);
                let rub = other & _mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(mu, zero);
                if rub != 0 {
                    let (vxj, vyj) = gather_xy(e.vel.as_ptr(), rub, j);
                    let (ux, uy) = (_mm512_sub_pd(vxi, vxj), _mm512_sub_pd(vyi, vyj));
                    let dot = _mm512_add_pd(_mm512_mul_pd(ux, tx), _mm512_mul_pd(uy, ty));
                    let c = _mm512_mul_pd(neg(mu), dot);
                    fcx = _mm512_mask_add_pd(fcx, rub, fcx, _mm512_mul_pd(c, tx));
                    fcy = _mm512_mask_add_pd(fcy, rub, fcy, _mm512_mul_pd(c, ty));
                }
            }
        }
        fx = _mm512_add_pd(fx, fcx);
        fy = _mm512_add_pd(fy, fcy);
        if e.walls {
            let d = e.domain;
            (fx, fy) = per_lane(fx, fy, |l, f| {
                f + walls::force(at(e.pos, i0 + l), d.size, d.wall_stiffness, d.wall_range)
            });
        }
        if let Some(n) = &e.noise {
            (fx, fy) = per_lane(fx, fy, |l, f| {
                let i = i0 + l;
                let c = e.bead_cell[i] as usize;
                let local = i as u32 - e.rings[c].start;
                f + noise::force(n.seed, n.step, n.cells[c].id, local, n.amplitude)
            });
        }

        let (a, b) = join(fx, fy);
        _mm512_storeu_pd(force.as_mut_ptr(), a);
        _mm512_storeu_pd(force.as_mut_ptr().add(8), b);
        let (a, b) = join(fcx, fcy);
        _mm512_storeu_pd(contact.as_mut_ptr(), a);
        _mm512_storeu_pd(contact.as_mut_ptr().add(8), b);
        if let Some((v, h)) = kick {
            let h = _mm512_set1_pd(h);
            let (a, b) = join(
                _mm512_add_pd(vxi, _mm512_mul_pd(fx, h)),
                _mm512_add_pd(vyi, _mm512_mul_pd(fy, h)),
            );
            _mm512_storeu_pd(v.as_mut_ptr(), a);
            _mm512_storeu_pd(v.as_mut_ptr().add(8), b);
        }
    }
}

// The batched pair prediction (prediction.hpp): predict_pair's operations in vector lanes. Each
// form computes, lane by lane, exactly the scalar expression tree of predict_pair and
// relative_state (the same operands, the same order, the same IEEE double operations), so the
// forms agree to the bit with each other and with one pair at a time
// (PairPrediction.TheBatchGivesTheBitsOfOnePairAtATime): which one a processor runs changes no
// result. No FMA is enabled in any of them (a contracted a·b + c rounds once, not twice).
#include <array>
#include <cstdint>

#include "spoutdem/collisions/prediction.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define SPOUTDEM_X86_BATCH 1
#endif

namespace spoutdem::collisions {
namespace {

void pairs_scalar(const Flight& a, const Flight* f, const std::uint32_t* idx, std::uint32_t m,
                  const Images& img, double now, double limit, double* t, double* gap2) {
  for (std::uint32_t j = 0; j < m; ++j) {
    const PairPrediction pp = predict_pair(a, f[idx[j]], img, now, limit);
    t[j] = pp.t;
    gap2[j] = pp.gap2;
  }
}

std::uint32_t reach_scalar(const std::array<double, 4>* c, const std::uint32_t* cand,
                           std::uint32_t m, const double p[3], double reach, const Images& img,
                           std::uint32_t* out) {
  std::uint32_t n = 0;
  for (std::uint32_t a = 0; a < m; ++a) {
    const std::array<double, 4>& ck = c[cand[a]];
    double d[3] = {p[0] - ck[0], p[1] - ck[1], p[2] - ck[2]};
    for (int k = 0; k < 3; ++k)
      if (img.length[k] > 0.0) d[k] = min_image(d[k], img.length[k]);
    const double r = reach + ck[3];
    if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r * r) out[n++] = cand[a];
  }
  return n;
}

#if defined(SPOUTDEM_X86_BATCH)

// Two lanes (SSE2, every x86-64 processor).
inline __m128d pick2(__m128d mask, __m128d yes, __m128d no) {
  return _mm_or_pd(_mm_and_pd(mask, yes), _mm_andnot_pd(mask, no));
}

// nearbyint in every lane: x ± 2^52 ∓ 2^52 rounds to an integer in the current (nearest-even)
// mode below 2^52; at or above it (and for inf, NaN) x is its own nearbyint. A ±0 result may
// differ in sign from nearbyint's, which the caller never sees: it subtracts l × the result only
// where |x| > 1/2, and dx − (±0) is dx for the nonzero dx there.
inline __m128d round_even2(__m128d x) {
  const __m128d big = _mm_set1_pd(4503599627370496.0), sign = _mm_set1_pd(-0.0);
  const __m128d s = _mm_or_pd(_mm_and_pd(sign, x), big);
  const __m128d r = _mm_sub_pd(_mm_add_pd(x, s), s);
  return pick2(_mm_cmplt_pd(_mm_andnot_pd(sign, x), big), r, x);
}

// min_image in every lane, deciding by `probe` (the displacement itself, or where it is at
// `now`): dx − l nearbyint(probe / l) where |probe| > l/2, else dx. The division only when a
// lane needs it (rare: a pair across the box's edge).
inline __m128d nearest_image2(__m128d dx, __m128d probe, double length) {
  const __m128d h = _mm_set1_pd(0.5 * length);
  const __m128d far =
      _mm_or_pd(_mm_cmpgt_pd(probe, h), _mm_cmplt_pd(probe, _mm_xor_pd(h, _mm_set1_pd(-0.0))));
  if (_mm_movemask_pd(far) == 0) return dx;
  const __m128d l = _mm_set1_pd(length);
  return pick2(far, _mm_sub_pd(dx, _mm_mul_pd(l, round_even2(_mm_div_pd(probe, l)))), dx);
}

// (a0 b0 + a1 b1) + a2 b2 in every lane, the scalar form's order.
inline __m128d dot2(const __m128d* a, const __m128d* b) {
  return _mm_add_pd(_mm_add_pd(_mm_mul_pd(a[0], b[0]), _mm_mul_pd(a[1], b[1])),
                    _mm_mul_pd(a[2], b[2]));
}

void pairs_sse2(const Flight& a, const Flight* f, const std::uint32_t* idx, std::uint32_t m,
                const Images& img, double now, double limit, double* t, double* gap2) {
  const __m128d at = _mm_set1_pd(a.t), zero = _mm_setzero_pd(), never = _mm_set1_pd(kNever);
  const __m128d vnow = _mm_set1_pd(now), vlimit = _mm_set1_pd(limit), ar = _mm_set1_pd(a.r);
  const __m128d sign = _mm_set1_pd(-0.0);
  std::uint32_t j = 0;
  for (; j + 2 <= m; j += 2) {
    const Flight& p = f[idx[j]];
    const Flight& q = f[idx[j + 1]];
    // Two flights transposed: lane 0 p's, lane 1 q's.
    const __m128d p01 = _mm_load_pd(p.x), p2t = _mm_load_pd(p.x + 2);
    const __m128d q01 = _mm_load_pd(q.x), q2t = _mm_load_pd(q.x + 2);
    const __m128d pv01 = _mm_load_pd(p.v), pv2r = _mm_load_pd(p.v + 2);
    const __m128d qv01 = _mm_load_pd(q.v), qv2r = _mm_load_pd(q.v + 2);
    const __m128d bx[3] = {_mm_unpacklo_pd(p01, q01), _mm_unpackhi_pd(p01, q01),
                           _mm_unpacklo_pd(p2t, q2t)};
    const __m128d bt = _mm_unpackhi_pd(p2t, q2t);
    const __m128d bv[3] = {_mm_unpacklo_pd(pv01, qv01), _mm_unpackhi_pd(pv01, qv01),
                           _mm_unpacklo_pd(pv2r, qv2r)};
    const __m128d br = _mm_unpackhi_pd(pv2r, qv2r);
    const __m128d tref = _mm_max_pd(at, bt);  // a.t > b.t ? a.t : b.t, as maxpd
    const __m128d da = _mm_sub_pd(tref, at), db = _mm_sub_pd(tref, bt);
    __m128d r[3], v[3];
    for (int k = 0; k < 3; ++k) {
      const __m128d xa = _mm_add_pd(_mm_set1_pd(a.x[k]), _mm_mul_pd(_mm_set1_pd(a.v[k]), da));
      const __m128d xb = _mm_add_pd(bx[k], _mm_mul_pd(bv[k], db));
      __m128d dx = _mm_sub_pd(xa, xb);
      v[k] = _mm_sub_pd(_mm_set1_pd(a.v[k]), bv[k]);
      if (img.length[k] > 0.0)
        dx = nearest_image2(dx, _mm_add_pd(dx, _mm_mul_pd(v[k], _mm_sub_pd(vnow, tref))),
                            img.length[k]);
      r[k] = dx;
    }
    const __m128d bb = dot2(r, v);
    const __m128d sigma = _mm_add_pd(ar, br);
    const __m128d g = _mm_sub_pd(dot2(r, r), _mm_mul_pd(sigma, sigma));
    const __m128d v2 = dot2(v, v);
    const __m128d disc = _mm_sub_pd(_mm_mul_pd(bb, bb), _mm_mul_pd(v2, g));
    const __m128d lhs = _mm_mul_pd(g, _mm_set1_pd(1.0 - 1e-9));
    const __m128d rhs = _mm_mul_pd(_mm_mul_pd(_mm_set1_pd(-2.0), bb), _mm_sub_pd(vlimit, tref));
    const __m128d root = _mm_sqrt_pd(disc);    // NaN where disc < 0: replaced below
    const __m128d nbb = _mm_xor_pd(bb, sign);  // −b: the sign flipped, as −bb
    __m128d tt = _mm_add_pd(tref, _mm_div_pd(g, _mm_add_pd(nbb, root)));
    tt = pick2(_mm_or_pd(_mm_cmpgt_pd(lhs, rhs), _mm_cmple_pd(disc, zero)), never, tt);
    tt = pick2(_mm_cmple_pd(g, zero), tref, tt);
    tt = pick2(_mm_cmpge_pd(bb, zero), never, tt);
    _mm_storeu_pd(t + j, tt);
    _mm_storeu_pd(gap2 + j, g);
  }
  pairs_scalar(a, f, idx + j, m - j, img, now, limit, t + j, gap2 + j);
}

std::uint32_t reach_sse2(const std::array<double, 4>* c, const std::uint32_t* cand, std::uint32_t m,
                         const double p[3], double reach, const Images& img, std::uint32_t* out) {
  const __m128d vreach = _mm_set1_pd(reach);
  std::uint32_t n = 0, a = 0;
  for (; a + 2 <= m; a += 2) {
    const double* c0 = c[cand[a]].data();
    const double* c1 = c[cand[a + 1]].data();
    const __m128d xy0 = _mm_loadu_pd(c0), zr0 = _mm_loadu_pd(c0 + 2);
    const __m128d xy1 = _mm_loadu_pd(c1), zr1 = _mm_loadu_pd(c1 + 2);
    const __m128d cc[3] = {_mm_unpacklo_pd(xy0, xy1), _mm_unpackhi_pd(xy0, xy1),
                           _mm_unpacklo_pd(zr0, zr1)};
    const __m128d cr = _mm_unpackhi_pd(zr0, zr1);
    __m128d d[3];
    for (int k = 0; k < 3; ++k) {
      d[k] = _mm_sub_pd(_mm_set1_pd(p[k]), cc[k]);
      if (img.length[k] > 0.0) d[k] = nearest_image2(d[k], d[k], img.length[k]);
    }
    const __m128d d2 = dot2(d, d);
    const __m128d r = _mm_add_pd(vreach, cr);
    const int bits = _mm_movemask_pd(_mm_cmplt_pd(d2, _mm_mul_pd(r, r)));
    if (bits & 1) out[n++] = cand[a];
    if (bits & 2) out[n++] = cand[a + 1];
  }
  return n + reach_scalar(c, cand + a, m - a, p, reach, img, out + n);
}

// Four lanes (AVX2; no FMA: the target names avx2 alone).
__attribute__((target("avx2"))) inline __m256d pick4(__m256d mask, __m256d yes, __m256d no) {
  return _mm256_blendv_pd(no, yes, mask);
}

// Four rows of four doubles into four columns.
__attribute__((target("avx2"))) inline void transpose4(const __m256d* row, __m256d* col) {
  const __m256d t0 = _mm256_unpacklo_pd(row[0], row[1]), t1 = _mm256_unpackhi_pd(row[0], row[1]);
  const __m256d t2 = _mm256_unpacklo_pd(row[2], row[3]), t3 = _mm256_unpackhi_pd(row[2], row[3]);
  col[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  col[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  col[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  col[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

// nearest_image2 and dot2 in four lanes, nearbyint as roundpd in the current mode.
__attribute__((target("avx2"))) inline __m256d nearest_image4(__m256d dx, __m256d probe,
                                                              double length) {
  const __m256d h = _mm256_set1_pd(0.5 * length);
  const __m256d far =
      _mm256_or_pd(_mm256_cmp_pd(probe, h, _CMP_GT_OQ),
                   _mm256_cmp_pd(probe, _mm256_xor_pd(h, _mm256_set1_pd(-0.0)), _CMP_LT_OQ));
  if (_mm256_movemask_pd(far) == 0) return dx;
  const __m256d l = _mm256_set1_pd(length);
  const __m256d n = _mm256_round_pd(_mm256_div_pd(probe, l), _MM_FROUND_CUR_DIRECTION);
  return pick4(far, _mm256_sub_pd(dx, _mm256_mul_pd(l, n)), dx);
}

__attribute__((target("avx2"))) inline __m256d dot4(const __m256d* a, const __m256d* b) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a[0], b[0]), _mm256_mul_pd(a[1], b[1])),
                       _mm256_mul_pd(a[2], b[2]));
}

// The same expression tree as the two lanes', with nearbyint as roundpd in the current mode.
__attribute__((target("avx2"))) void pairs_avx2(const Flight& a, const Flight* f,
                                                const std::uint32_t* idx, std::uint32_t m,
                                                const Images& img, double now, double limit,
                                                double* t, double* gap2) {
  const __m256d at = _mm256_set1_pd(a.t), zero = _mm256_setzero_pd(),
                never = _mm256_set1_pd(kNever);
  const __m256d vnow = _mm256_set1_pd(now), vlimit = _mm256_set1_pd(limit),
                ar = _mm256_set1_pd(a.r);
  const __m256d sign = _mm256_set1_pd(-0.0);
  for (std::uint32_t j = 0; j < m; j += 4) {
    // Four flights (x0 x1 x2 t | v0 v1 v2 r each) transposed into one vector per field; a last
    // batch of fewer repeats its last candidate in the spare lanes, whose results are dropped.
    const std::uint32_t left = m - j;
    __m256d pos[4], vel[4];
    for (std::uint32_t q = 0; q < 4; ++q) {
      const Flight& b = f[idx[j + (q < left ? q : left - 1)]];
      pos[q] = _mm256_load_pd(b.x);
      vel[q] = _mm256_load_pd(b.v);
    }
    __m256d pc[4], vc[4];
    transpose4(pos, pc);  // x0, x1, x2, t
    transpose4(vel, vc);  // v0, v1, v2, r
    const __m256d bt = pc[3], br = vc[3];
    const __m256d tref = _mm256_max_pd(at, bt);
    const __m256d da = _mm256_sub_pd(tref, at), db = _mm256_sub_pd(tref, bt);
    __m256d r[3], v[3];
    for (int k = 0; k < 3; ++k) {
      const __m256d xa =
          _mm256_add_pd(_mm256_set1_pd(a.x[k]), _mm256_mul_pd(_mm256_set1_pd(a.v[k]), da));
      const __m256d xb = _mm256_add_pd(pc[k], _mm256_mul_pd(vc[k], db));
      __m256d dx = _mm256_sub_pd(xa, xb);
      v[k] = _mm256_sub_pd(_mm256_set1_pd(a.v[k]), vc[k]);
      if (img.length[k] > 0.0)
        dx = nearest_image4(dx, _mm256_add_pd(dx, _mm256_mul_pd(v[k], _mm256_sub_pd(vnow, tref))),
                            img.length[k]);
      r[k] = dx;
    }
    const __m256d bb = dot4(r, v);
    const __m256d sigma = _mm256_add_pd(ar, br);
    const __m256d g = _mm256_sub_pd(dot4(r, r), _mm256_mul_pd(sigma, sigma));
    const __m256d v2 = dot4(v, v);
    const __m256d disc = _mm256_sub_pd(_mm256_mul_pd(bb, bb), _mm256_mul_pd(v2, g));
    const __m256d lhs = _mm256_mul_pd(g, _mm256_set1_pd(1.0 - 1e-9));
    const __m256d rhs =
        _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(-2.0), bb), _mm256_sub_pd(vlimit, tref));
    const __m256d root = _mm256_sqrt_pd(disc);
    __m256d tt =
        _mm256_add_pd(tref, _mm256_div_pd(g, _mm256_add_pd(_mm256_xor_pd(bb, sign), root)));
    tt = pick4(
        _mm256_or_pd(_mm256_cmp_pd(lhs, rhs, _CMP_GT_OQ), _mm256_cmp_pd(disc, zero, _CMP_LE_OQ)),
        never, tt);
    tt = pick4(_mm256_cmp_pd(g, zero, _CMP_LE_OQ), tref, tt);
    tt = pick4(_mm256_cmp_pd(bb, zero, _CMP_GE_OQ), never, tt);
    if (left >= 4) {
      _mm256_storeu_pd(t + j, tt);
      _mm256_storeu_pd(gap2 + j, g);
    } else {
      alignas(32) double tl[4], gl[4];
      _mm256_store_pd(tl, tt);
      _mm256_store_pd(gl, g);
      for (std::uint32_t q = 0; q < left; ++q) {
        t[j + q] = tl[q];
        gap2[j + q] = gl[q];
      }
    }
  }
}

__attribute__((target("avx2"))) std::uint32_t reach_avx2(const std::array<double, 4>* c,
                                                         const std::uint32_t* cand, std::uint32_t m,
                                                         const double p[3], double reach,
                                                         const Images& img, std::uint32_t* out) {
  const __m256d vreach = _mm256_set1_pd(reach);
  std::uint32_t n = 0;
  for (std::uint32_t a = 0; a < m; a += 4) {
    // A last batch of fewer repeats its last candidate in the spare lanes (their bits dropped).
    const std::uint32_t left = m - a;
    __m256d row[4], cc[4];
    for (std::uint32_t q = 0; q < 4; ++q)
      row[q] = _mm256_loadu_pd(c[cand[a + (q < left ? q : left - 1)]].data());
    transpose4(row, cc);  // x, y, z, radius
    __m256d d[3];
    for (int k = 0; k < 3; ++k) {
      d[k] = _mm256_sub_pd(_mm256_set1_pd(p[k]), cc[k]);
      if (img.length[k] > 0.0) d[k] = nearest_image4(d[k], d[k], img.length[k]);
    }
    const __m256d d2 = dot4(d, d);
    const __m256d r = _mm256_add_pd(vreach, cc[3]);
    auto bits = static_cast<unsigned>(
        _mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(r, r), _CMP_LT_OQ)));
    if (left < 4) bits &= (1u << left) - 1u;
    for (std::uint32_t q = 0; bits != 0; ++q, bits >>= 1)
      if (bits & 1u) out[n++] = cand[a + q];
  }
  return n;
}

bool has_avx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
}

#endif

}  // namespace

#if defined(SPOUTDEM_X86_BATCH)
const PairBatch predict_pairs_narrow = &pairs_sse2;
const PairBatch predict_pairs_wide = has_avx2() ? &pairs_avx2 : nullptr;
const ReachBatch within_reach_narrow = &reach_sse2;
const ReachBatch within_reach_wide = has_avx2() ? &reach_avx2 : nullptr;
#else
const PairBatch predict_pairs_narrow = &pairs_scalar;
const PairBatch predict_pairs_wide = nullptr;
const ReachBatch within_reach_narrow = &reach_scalar;
const ReachBatch within_reach_wide = nullptr;
#endif

// The form is chosen at the first call (a function-local static: no order of static
// initialisation to depend on), the same for every call after it.
std::uint32_t within_reach(const std::array<double, 4>* c, const std::uint32_t* cand,
                           std::uint32_t m, const double p[3], double reach, const Images& img,
                           std::uint32_t* out) {
#if defined(SPOUTDEM_X86_BATCH)
  static const ReachBatch chosen = has_avx2() ? &reach_avx2 : &reach_sse2;
#else
  static const ReachBatch chosen = &reach_scalar;
#endif
  return chosen(c, cand, m, p, reach, img, out);
}

void predict_pairs(const Flight& a, const Flight* f, const std::uint32_t* idx, std::uint32_t m,
                   const Images& img, double now, double limit, double* t, double* gap2) {
#if defined(SPOUTDEM_X86_BATCH)
  static const PairBatch chosen = has_avx2() ? &pairs_avx2 : &pairs_sse2;
#else
  static const PairBatch chosen = &pairs_scalar;
#endif
  chosen(a, f, idx, m, img, now, limit, t, gap2);
}

}  // namespace spoutdem::collisions

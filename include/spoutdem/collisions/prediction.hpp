// Event prediction for hard spheres on straight lines (docs/model.md §3.2): pair contact times
// t = (−b − sqrt(b² − v²(r² − σ²)))/v² (evaluated as (r² − σ²)/(−b + sqrt(disc)) to avoid
// cancellation), wall contact times, cell-face crossing times and minimum-image displacements.
// Pure functions of the flight states: a prediction does not depend on when it is made, only on
// the two states (each a position at its own local time), so the engine and a brute-force search
// compute bit-identical times. Times in s, lengths in m, velocities in m/s.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <limits>

namespace spoutdem::collisions {

inline constexpr double kNever = std::numeric_limits<double>::infinity();

/// The straight-line state of one sphere: position x at its local time t, velocity v, radius r.
/// 64 bytes, one cache line: everything a pair prediction reads about one sphere.
struct alignas(64) Flight {
  double x[3];
  double t;
  double v[3];
  double r;
};

/// Position component k of f at time t (lazy advancement).
inline double position_at(const Flight& f, int k, double t) {
  return f.x[k] + f.v[k] * (t - f.t);
}

/// Minimum image of a displacement component for a periodic length L. Positions are not
/// wrapped inside a step (a sphere keeps its straight line), so dx may be any multiple of L off.
inline double min_image(double dx, double length) {
  if (dx > 0.5 * length || dx < -0.5 * length) dx -= length * std::nearbyint(dx / length);
  return dx;
}

/// Periodic lengths per axis; 0 for an axis with walls (no image).
struct Images {
  double length[3] = {0.0, 0.0, 0.0};
};

/// Relative position r = x_a − x_b and velocity v = v_a − v_b at time t, in the periodic image
/// that is the nearest at time `now` (the image two spheres meet in is the nearest one when
/// they are predicted as cell neighbours, not necessarily at an older reference time).
inline void relative_state(const Flight& a, const Flight& b, const Images& img, double t,
                           double now, double r[3], double v[3]) {
  for (int k = 0; k < 3; ++k) {
    double dx = position_at(a, k, t) - position_at(b, k, t);
    v[k] = a.v[k] - b.v[k];
    if (img.length[k] > 0.0) {
      const double l = img.length[k];
      const double at_now = dx + v[k] * (now - t);
      if (at_now > 0.5 * l || at_now < -0.5 * l) dx -= l * std::nearbyint(at_now / l);
    }
    r[k] = dx;
  }
}

/// Result of a pair prediction: contact time (kNever if none) and the gap r² − σ² at the
/// reference time (≤ 0: touching or overlapping already).
struct PairPrediction {
  double t;
  double gap2;
};

/// Contact time of spheres a and b, evaluated from the reference time max(t_a, t_b) in the
/// image nearest at `now`. Returns kNever for a separating or tangent pair (b ≥ 0) and for a
/// miss (disc ≤ 0); returns the reference time for an approaching pair that already touches
/// (r² ≤ σ², round-off contact): never a collision for a separating pair, always at once for an
/// approaching one in contact. A function of the two states and the image only.
///
/// With a `limit`, also kNever for a contact that certainly comes after it, decided from a bound
/// rather than from t: the contact time is at least gap²/(−2b) after the reference time (the
/// root's denominator −b + sqrt(b² − v² gap²) is at most −2b), and a pair is cut only when that
/// bound exceeds limit − t_ref by a relative 1e-9, far above the few ulps of round-off in t. Every
/// contact at or before the limit gets the same bits as without one. (The cut once spared the
/// square root; with the selects below it only keeps late contacts out of the callers' minimum.)
inline PairPrediction predict_pair(const Flight& a, const Flight& b, const Images& img, double now,
                                   double limit = kNever) {
  const double tref = a.t > b.t ? a.t : b.t;
  double r[3], v[3];
  relative_state(a, b, img, tref, now, r, v);
  const double bb = r[0] * v[0] + r[1] * v[1] + r[2] * v[2];
  const double sigma = a.r + b.r;
  const double gap2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] - sigma * sigma;
  // Written as selects rather than early returns: in a dense bed whether a neighbour approaches,
  // touches or comes too late is close to a coin toss, and mispredicted branches would cost more
  // than the square root and the division computed for every pair. Every case returns the value
  // the branches would (the contact time's expression is unchanged; a comparison with a NaN is
  // false in both forms).
  const double v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  const double disc = bb * bb - v2 * gap2;
  const double lhs = gap2 * (1.0 - 1e-9), rhs = -2.0 * bb * (limit - tref);
#if defined(__SSE2__)
  const __m128d zero = _mm_setzero_pd(), never = _mm_set_sd(kNever);
  const __m128d d = _mm_set_sd(disc), g = _mm_set_sd(gap2), s = _mm_set_sd(bb);
  const __m128d root = _mm_sqrt_sd(zero, d);  // NaN where disc < 0: replaced below
  __m128d t = _mm_add_sd(_mm_set_sd(tref), _mm_div_sd(g, _mm_add_sd(_mm_set_sd(-bb), root)));
  const auto pick = [](__m128d m, __m128d yes, __m128d no) {
    return _mm_or_pd(_mm_and_pd(m, yes), _mm_andnot_pd(m, no));
  };
  t = pick(_mm_or_pd(_mm_cmpgt_sd(_mm_set_sd(lhs), _mm_set_sd(rhs)), _mm_cmple_sd(d, zero)), never,
           t);
  t = pick(_mm_cmple_sd(g, zero), _mm_set_sd(tref), t);
  t = pick(_mm_cmpge_sd(s, zero), never, t);
  return {_mm_cvtsd_f64(t), gap2};
#else
  if (bb >= 0.0) return {kNever, gap2};
  if (gap2 <= 0.0) return {tref, gap2};
  if (lhs > rhs || disc <= 0.0) return {kNever, gap2};
  return {tref + gap2 / (-bb + std::sqrt(disc)), gap2};
#endif
}

/// predict_pair(a, f[idx[j]], img, now, limit) for every j < m, into t[j] and gap2[j]: the same
/// bits, several pairs at a time (prediction.cpp). A sphere's prediction takes the earliest of
/// its candidates; written one pair at a time with the best so far as the limit, each pair's
/// square root and division waited on the comparison before it. Here no pair depends on another,
/// the limit is fixed for the batch (a contact after the best so far cannot be the earliest
/// anyway), and the caller takes the minimum afterwards. Every operation is the scalar form's,
/// in the same order, on the same IEEE doubles: vector lanes round as scalars do, no contraction
/// is possible (no FMA is enabled), and nearbyint is the current (nearest-even) mode's rounding.
/// Runs the widest form the processor has; all give the same bits.
void predict_pairs(const Flight& a, const Flight* f, const std::uint32_t* idx, std::uint32_t m,
                   const Images& img, double now, double limit, double* t, double* gap2);
/// The forms predict_pairs() chooses from (x86-64: two lanes with SSE2, four with AVX2; else
/// one pair at a time), for the tests; predict_pairs_wide is null where the processor lacks AVX2.
using PairBatch = void (*)(const Flight&, const Flight*, const std::uint32_t*, std::uint32_t,
                           const Images&, double, double, double*, double*);
extern const PairBatch predict_pairs_narrow;
extern const PairBatch predict_pairs_wide;

/// The candidates k = cand[a] (a < m) whose ball (centre c[k][0..2], radius c[k][3] + reach)
/// reaches the point p: |p − c_k|² < (reach + c[k][3])², the displacement's component on an
/// axis with img.length > 0 taken to its nearest image as min_image does. Writes those k to
/// out in the order of cand and returns their count; the same decisions as the scalar test for
/// every candidate, several at a time (as predict_pairs).
std::uint32_t within_reach(const std::array<double, 4>* c, const std::uint32_t* cand,
                           std::uint32_t m, const double p[3], double reach, const Images& img,
                           std::uint32_t* out);
/// The forms within_reach() chooses from, for the tests (wide: null without AVX2).
using ReachBatch = std::uint32_t (*)(const std::array<double, 4>*, const std::uint32_t*,
                                     std::uint32_t, const double*, double, const Images&,
                                     std::uint32_t*);
extern const ReachBatch within_reach_narrow;
extern const ReachBatch within_reach_wide;

/// Wall contact along one axis of the box [0, L]: the time at which the sphere's surface
/// reaches the face it moves towards, and that face (0 low, 1 high); kNever if at rest on that
/// axis. A sphere already at or beyond the face collides at its reference time.
struct WallPrediction {
  double t;
  int side;
};
inline WallPrediction predict_wall(const Flight& f, int k, double length) {
  const double v = f.v[k];
#if defined(__SSE2__)
  // Selects, as in predict_pair: the direction of a sphere in a bed is a coin toss per axis.
  const __m128d zero = _mm_setzero_pd(), vv = _mm_set_sd(v);
  const __m128d neg = _mm_cmplt_sd(vv, zero), pos = _mm_cmpgt_sd(vv, zero);
  const auto pick = [](__m128d m, __m128d yes, __m128d no) {
    return _mm_or_pd(_mm_and_pd(m, yes), _mm_andnot_pd(m, no));
  };
  const __m128d gap = pick(neg, _mm_set_sd(f.x[k] - f.r), _mm_set_sd(length - f.r - f.x[k]));
  const __m128d speed = pick(neg, _mm_set_sd(-v), vv);
  __m128d t = _mm_add_sd(_mm_set_sd(f.t), _mm_div_sd(gap, speed));  // v = 0: replaced below
  t = pick(_mm_cmple_sd(gap, zero), _mm_set_sd(f.t), t);
  t = pick(_mm_or_pd(neg, pos), t, _mm_set_sd(kNever));
  return {_mm_cvtsd_f64(t), v > 0.0 ? 1 : 0};
#else
  if (v < 0.0) {
    const double gap = f.x[k] - f.r;
    return {gap <= 0.0 ? f.t : f.t + gap / -v, 0};
  }
  if (v > 0.0) {
    const double gap = length - f.r - f.x[k];
    return {gap <= 0.0 ? f.t : f.t + gap / v, 1};
  }
  return {kNever, 0};
#endif
}

/// Time at which coordinate x_k + offset reaches the plane `face` (moving towards it), never
/// earlier than the local time; kNever if moving away or at rest.
inline double predict_face(const Flight& f, int k, double offset, double face) {
  const double gap = face - (f.x[k] + offset);
  if (f.v[k] > 0.0) return gap <= 0.0 ? f.t : f.t + gap / f.v[k];
  if (f.v[k] < 0.0) return gap >= 0.0 ? f.t : f.t + gap / f.v[k];
  return kNever;
}

}  // namespace spoutdem::collisions

// The TVD convection's face value, shared by the momentum update and its budget (internal to gas).
#pragma once

namespace spoutdem::gas::detail {

/// Bounded face value of phi between L and R for mass flux F (van Leer limiter, or upwind).
inline double face_value(double f, double ll, double l, double r, double rr, bool tvd) {
  const double up = f >= 0.0 ? l : r;
  if (!tvd) return up;
  const double down = f >= 0.0 ? r : l;
  const double upup = f >= 0.0 ? ll : rr;
  const double d = down - up, q = up - upup;
  if (q * d <= 0.0) return up;
  return up + q * d / (q + d);
}

}  // namespace spoutdem::gas::detail

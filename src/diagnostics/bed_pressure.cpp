#include "spoutdem/diagnostics/bed_pressure.hpp"

#include "spoutdem/core/error.hpp"

namespace spoutdem::diagnostics {

double bed_pressure_drop_Pa(const grid::Field& pressure, double outlet_pressure_Pa) {
  const auto& n = pressure.interior();
  SPOUTDEM_ASSERT(n[0] > 0 && n[1] > 0 && n[2] > 0, "bed pressure drop of an empty field");
  double sum = 0.0;
  for (int j = 0; j < n[1]; ++j)
    for (int i = 0; i < n[0]; ++i) sum += pressure(i, j, 0);
  return sum / (static_cast<double>(n[0]) * static_cast<double>(n[1])) - outlet_pressure_Pa;
}

}  // namespace spoutdem::diagnostics

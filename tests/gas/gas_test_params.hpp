// The gas tests' solver parameters: the manifest's defaults (config::GasConfig{} under the
// manifest's default gravity, through the assembly layer sim/assemble.hpp; the defaults live only
// in config/job_config.hpp), edited by each test.
#pragma once

#include "spoutdem/config/job_config.hpp"
#include "spoutdem/gas/gas_solver.hpp"
#include "spoutdem/sim/assemble.hpp"

namespace spoutdem::gas::test {

inline GasParams manifest_defaults() {
  return sim::assemble::gas_params(config::GasConfig{}, config::JobConfig{}.gravity_m_s2);
}

/// The defaults with `edit` applied.
template <class Edit>
GasParams gas_params(Edit&& edit) {
  GasParams p = manifest_defaults();
  edit(p);
  return p;
}

}  // namespace spoutdem::gas::test

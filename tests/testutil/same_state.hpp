// expect_same_state: two run states (sim::SimState) equal bit for bit, every scalar, every store
// field and every grid array; for the resume and guard tests (tests/worker, tests/sim).
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "spoutdem/sim/sim_state.hpp"

namespace spoutdem::testutil {

/// Every scalar, every store field (particles, droplets, nozzles) and every grid array equal bit
/// for bit.
inline void expect_same_state(const sim::SimState& a, const sim::SimState& b) {
  a.for_each_scalar([&](const char* name, const auto& va) {
    b.for_each_scalar([&](const char* nb, const auto& vb) {
      if (std::string(name) == nb) {
        if constexpr (std::is_same_v<std::decay_t<decltype(va)>, std::decay_t<decltype(vb)>>) {
          EXPECT_EQ(std::memcmp(&va, &vb, sizeof(va)), 0) << "scalar " << name;
        }
      }
    });
  });
  std::vector<std::pair<std::string, std::vector<char>>> fa, fb;
  auto collect = [](auto& out) {
    return [&out](const particles::FieldInfo& info, const auto& v) {
      const auto* p = reinterpret_cast<const char*>(v.data());
      out.emplace_back(std::string(info.h5_name),
                       std::vector<char>(p, p + v.size() * sizeof(v[0])));
    };
  };
  a.for_each_store([&](const char*, const auto& store) { store.for_each_field(collect(fa)); });
  b.for_each_store([&](const char*, const auto& store) { store.for_each_field(collect(fb)); });
  auto collect_arrays = [](auto& out) {
    return [&out](const char* name, const std::vector<double>& v) {
      const auto* p = reinterpret_cast<const char*>(v.data());
      out.emplace_back(std::string(name), std::vector<char>(p, p + v.size() * sizeof(double)));
    };
  };
  a.for_each_array(collect_arrays(fa));
  b.for_each_array(collect_arrays(fb));
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i)
    EXPECT_TRUE(fa[i].second == fb[i].second) << "field " << fa[i].first << " differs";
}

}  // namespace spoutdem::testutil

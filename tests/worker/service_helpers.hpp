// Helpers for the end-to-end service tests: drive the real CLI, compare final states and
// catalogue rows bit for bit.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "spoutdem/catalog/catalog.hpp"
#include "spoutdem/checkpoint/checkpoint.hpp"
#include "testutil/testutil.hpp"

namespace spoutdem::testutil {

inline std::filesystem::path service_manifest(const std::string& name) {
  return source_dir() / "tests" / "data" / "service" / name;
}

inline ProcessResult cli(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {spoutdem_binary().string()};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv);
}

inline std::filesystem::path newest_checkpoint(const std::filesystem::path& run_dir) {
  const auto all = checkpoint::list_checkpoints(run_dir / "checkpoints");
  return all.empty() ? std::filesystem::path() : all.back();
}

/// Every scalar and every particle field equal bit for bit.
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

/// All rows of a table for a job, ordered by its key, as catalogue values.
inline catalog::QueryResult rows(const std::filesystem::path& root, const std::string& table,
                                 const std::string& job, const std::string& order) {
  return catalog::query_readonly(
      catalog::Catalog::default_path(root),
      "SELECT * FROM " + table + " WHERE job_id = '" + job + "' ORDER BY " + order);
}

inline void expect_same_rows(const catalog::QueryResult& a, const catalog::QueryResult& b,
                             const std::string& what) {
  ASSERT_EQ(a.columns, b.columns) << what;
  ASSERT_EQ(a.rows.size(), b.rows.size()) << what;
  for (std::size_t r = 0; r < a.rows.size(); ++r)
    for (std::size_t c = 0; c < a.columns.size(); ++c) {
      const auto& x = a.rows[r][c];
      const auto& y = b.rows[r][c];
      ASSERT_EQ(x.index(), y.index()) << what << " row " << r << " " << a.columns[c];
      if (std::holds_alternative<double>(x)) {
        const double dx = std::get<double>(x), dy = std::get<double>(y);
        EXPECT_EQ(std::memcmp(&dx, &dy, sizeof(double)), 0)
            << what << " row " << r << " " << a.columns[c];
      } else {
        EXPECT_TRUE(x == y) << what << " row " << r << " " << a.columns[c];
      }
    }
}

}  // namespace spoutdem::testutil

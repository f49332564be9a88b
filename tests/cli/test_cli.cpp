// The command line of docs/service.md through the real executable: every broken manifest of the
// corpus is refused with exit 2 naming its JSON pointer and nothing is created under the root;
// every job in jobs/ validates; query is read-only; status reports the jobs.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "testutil/testutil.hpp"

using namespace spoutdem::testutil;
namespace fs = std::filesystem;

namespace {
ProcessResult cli(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {spoutdem_binary().string()};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv);
}
fs::path broken_dir() {
  return source_dir() / "tests" / "data" / "manifests" / "broken";
}
}  // namespace

TEST(Cli, EveryBrokenManifestIsRefusedWithItsPointerAndNothingIsWritten) {
  const auto expected = nlohmann::json::parse(read_file(broken_dir() / "expected_pointers.json"));
  ASSERT_GE(expected.size(), 20u);
  for (const auto& [file, info] : expected.items()) {
    SCOPED_TRACE(file);
    const std::string path = (broken_dir() / file).string();
    const std::string pointer = info["pointer"].get<std::string>();
    const std::string shown = pointer.empty() ? "(document)" : pointer;
    const auto v = cli({"validate", path});
    EXPECT_EQ(v.exit_code, 2) << v.output;
    EXPECT_NE(v.output.find(shown), std::string::npos) << v.output;
    TempDir root("spoutdem-broken");
    const auto r = cli({"run", path, "--root", root.path().string()});
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(shown), std::string::npos) << r.output;
    EXPECT_TRUE(fs::is_empty(root.path())) << "something was written for a refused manifest";
    const auto s = cli({"submit", path, "--root", root.path().string()});
    EXPECT_EQ(s.exit_code, 2) << s.output;
    EXPECT_TRUE(fs::is_empty(root.path()));
  }
}

TEST(Cli, EveryJobValidates) {
  for (const auto& e : fs::directory_iterator(source_dir() / "jobs")) {
    if (e.path().extension() != ".json") continue;
    const auto r = cli({"validate", e.path().string()});
    EXPECT_EQ(r.exit_code, 0) << e.path() << "\n" << r.output;
  }
}

TEST(Cli, BadOverrideIsRefusedNamingThePointer) {
  TempDir root("spoutdem-set");
  const std::string demo = (source_dir() / "jobs" / "demo.json").string();
  auto r = cli({"run", demo, "--root", root.path().string(), "--set", "/numerics/flow_dt_s=-1"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/numerics/flow_dt_s"), std::string::npos) << r.output;
  r = cli({"run", demo, "--root", root.path().string(), "--set", "no-equals-sign"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(fs::is_empty(root.path()));
}

TEST(Cli, QueryIsReadOnlyAndStatusReportsJobs) {
  TempDir root("spoutdem-query");
  const std::string job = (source_dir() / "tests" / "data" / "service" / "worker-1.json").string();
  ASSERT_EQ(cli({"run", job, "--root", root.path().string()}).exit_code, 0);
  auto q = cli({"query", "--root", root.path().string(), "--csv",
                "SELECT COUNT(*) AS n FROM psd_samples WHERE job_id = 'w1'"});
  EXPECT_EQ(q.exit_code, 0) << q.output;
  // end 0.1 s, a sample every 0.01 s from t = 0: 11 rows.
  EXPECT_NE(q.output.find("n\n11"), std::string::npos) << q.output;
  // No gas in this scene: no bed pressure drop in any sample.
  q = cli({"query", "--root", root.path().string(), "--csv",
           "SELECT COUNT(*) AS n FROM psd_samples WHERE job_id = 'w1' AND "
           "bed_pressure_drop_Pa IS NULL"});
  EXPECT_NE(q.output.find("n\n11"), std::string::npos) << q.output;
  for (const char* sql :
       {"DELETE FROM jobs", "DROP TABLE jobs", "INSERT INTO jobs(job_id) VALUES('x')",
        "UPDATE jobs SET state = 'queued'", "SELEC nonsense"}) {
    const auto w = cli({"query", "--root", root.path().string(), sql});
    EXPECT_EQ(w.exit_code, 2) << sql << "\n" << w.output;
  }
  const auto after =
      cli({"query", "--root", root.path().string(), "--json", "SELECT job_id, state FROM jobs"});
  EXPECT_NE(after.output.find("\"done\""), std::string::npos) << after.output;
  const auto st = cli({"status", "--root", root.path().string(), "--json"});
  ASSERT_EQ(st.exit_code, 0) << st.output;
  const auto j = nlohmann::json::parse(st.output);
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["state"], "done");
  EXPECT_DOUBLE_EQ(j[0]["progress"].get<double>(), 1.0);
}

TEST(Cli, UnstableCoupledSceneIsRefusedWhenAskedAndNothingIsWritten) {
  // The hover scene with a flow step 3x its gas CFL limit: with stability_checks "refuse" the
  // run is refused before the run folder exists, naming the pointer and the limit.
  TempDir root("spoutdem-cli-stability");
  const std::string job = (source_dir() / "tests/data/coupled/hover.json").string();
  const auto r =
      cli({"run", job, "--root", root.path().string(), "--set",
           "/numerics/stability_checks=\"refuse\"", "--set", "/numerics/flow_dt_s=0.01"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/numerics/flow_dt_s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("gas step limit"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(root.path() / "runs" / "hover"));
}

TEST(Cli, SprayInAPeriodicVesselIsRefusedNamingTheAxis) {
  // Droplets are removed at walls; a periodic axis has none: refused before anything is written.
  TempDir root("spoutdem-cli-spray-periodic");
  const std::string job = (source_dir() / "tests/data/service/sprayed.json").string();
  const auto r =
      cli({"run", job, "--root", root.path().string(), "--set", "/vessel/periodic={\"x\": true}"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/vessel/periodic/x"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(root.path() / "runs" / "sprayed"));
}

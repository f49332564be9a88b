// The gas of a run as users read it, end to end through the real executable: a short run of the
// fluidized-bed service scene (1500 beads, 6 x 2 x 30 grid) with snapshots, checkpoints and psd
// samples every 5 ms writes a gas snapshot series that tests/output/check_xdmf.py accepts, whose
// fields are the checkpoint's gas arrays of the same step without their ghost layers (mapped here
// by hand: two ghosts on every side), and whose catalogue rows and status.json carry the bed
// pressure drop computed from that same pressure field.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <array>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "spoutdem/catalog/query.hpp"
#include "spoutdem/checkpoint/h5.hpp"
#include "worker/service_helpers.hpp"

using namespace spoutdem;
using namespace spoutdem::testutil;
namespace fs = std::filesystem;

namespace {

constexpr int kGhosts = 2;

/// The run, made once for the suite; t = 0 to 0.02 s, outputs every 0.005 s.
struct GasRun {
  TempDir root{"spoutdem-gas-output"};
  fs::path run;
  nlohmann::json manifest;
  std::array<int, 3> n{};  // nx, ny, nz
  GasRun() {
    const auto r =
        cli({"run", service_manifest("fluidized.json").string(), "--root", root.path().string(),
             "--set", "/run/end_time_s=0.02", "--set", "/output/snapshot_interval_s=0.005", "--set",
             "/output/checkpoint_interval_s=0.005", "--set", "/output/psd_sample_interval_s=0.005",
             "--set", "/output/keep_checkpoints=20"});
    EXPECT_EQ(r.exit_code, 0) << r.output;
    run = root.path() / "runs" / "fluidized";
    manifest = nlohmann::json::parse(read_file(run / "manifest.json"));
    const auto& g = manifest["gas"]["grid"];
    n = {g["nx"].get<int>(), g["ny"].get<int>(), g["nz"].get<int>()};
  }
  double outlet_pressure() const { return manifest["gas"]["outlet_pressure_Pa"].get<double>(); }
};
const GasRun& gas_run() {
  static GasRun r;
  return r;
}

/// Flat index of point (i, j, k) of a checkpoint grid array whose interior extents are e.
std::size_t flat(const std::array<int, 3>& e, int i, int j, int k) {
  return static_cast<std::size_t>((i + kGhosts) +
                                  (e[0] + 2 * kGhosts) *
                                      ((j + kGhosts) + (e[1] + 2 * kGhosts) * (k + kGhosts)));
}

/// The bed pressure drop as defined for the catalogue, from a checkpoint's /gas/p_Pa: the mean of
/// the bottom cell layer minus the outlet pressure.
double bed_drop_from_checkpoint(const std::vector<double>& p, const std::array<int, 3>& n,
                                double outlet_Pa) {
  double sum = 0.0;
  for (int j = 0; j < n[1]; ++j)
    for (int i = 0; i < n[0]; ++i) sum += p.at(flat(n, i, j, 0));
  return sum / (n[0] * n[1]) - outlet_Pa;
}

struct GasFile {
  double time_s = 0.0;
  std::vector<hsize_t> dims;  // of pressure_Pa
  std::vector<double> p, eps, u;
  double outlet_Pa = 0.0;
};

GasFile read_gas(const fs::path& file) {
  h5::silence_errors();
  GasFile g;
  h5::Handle f = h5::file(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), file.string());
  g.time_s = h5::read_attribute<double>(f.get(), "time_s");
  g.outlet_Pa = h5::read_attribute<double>(f.get(), "outlet_pressure_Pa");
  const auto read = [&](const char* name, std::vector<hsize_t>* dims) {
    h5::Handle d = h5::dataset(H5Dopen2(f.get(), name, H5P_DEFAULT), name);
    h5::Handle s = h5::dataspace(H5Dget_space(d.get()), name);
    if (dims != nullptr) {
      dims->resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s.get())));
      H5Sget_simple_extent_dims(s.get(), dims->data(), nullptr);
    }
    std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s.get())));
    EXPECT_GE(H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
    return v;
  };
  g.p = read("pressure_Pa", &g.dims);
  g.eps = read("eps_f", nullptr);
  g.u = read("velocity_m_s", nullptr);
  return g;
}

/// Every gas snapshot by its time.
std::map<double, fs::path> gas_files_by_time(const fs::path& run) {
  std::map<double, fs::path> out;
  for (const auto& e : fs::directory_iterator(run / "snapshots")) {
    const std::string name = e.path().filename().string();
    if (name.starts_with("gas_") && name.ends_with(".h5"))
      out.emplace(read_gas(e.path()).time_s, e.path());
  }
  return out;
}

}  // namespace

TEST(GasOutput, GasSnapshotsOpenWithTheStatedShape) {
  const GasRun& r = gas_run();
  const fs::path xdmf = r.run / "snapshots" / "gas.xdmf";
  ASSERT_TRUE(fs::exists(xdmf));
  const auto files = gas_files_by_time(r.run);
  EXPECT_EQ(files.size(), 5u);  // t = 0, 0.005, ..., 0.02
  for (const auto& [t, file] : files)
    EXPECT_EQ(read_gas(file).dims, (std::vector<hsize_t>{30, 2, 6})) << file;
  if (!fs::exists("/usr/bin/python3")) GTEST_SKIP() << "/usr/bin/python3 missing";
  const auto py = run_process(
      {"/usr/bin/python3", (source_dir() / "tests/output/check_xdmf.py").string(), "--grids", "5",
       xdmf.string(), (r.run / "snapshots" / "particles.xdmf").string()});
  if (py.exit_code == 77) GTEST_SKIP() << py.output;
  EXPECT_EQ(py.exit_code, 0) << py.output;
}

TEST(GasOutput, GasSnapshotHoldsTheCheckpointFieldsOfTheSameStep) {
  const GasRun& r = gas_run();
  const auto files = gas_files_by_time(r.run);
  const std::array<int, 3> n = r.n;
  std::size_t matched = 0;
  for (const fs::path& ckpt : checkpoint::list_checkpoints(r.run / "checkpoints")) {
    const sim::SimState st = checkpoint::read_checkpoint(ckpt, "");
    const auto it = files.find(st.time_s);
    if (it == files.end()) continue;  // a checkpoint between snapshots
    ++matched;
    SCOPED_TRACE(ckpt.string() + " and " + it->second.string());
    const GasFile g = read_gas(it->second);
    EXPECT_EQ(g.outlet_Pa, r.outlet_pressure());
    const std::array<std::array<int, 3>, 3> faces = {
        {{n[0] + 1, n[1], n[2]}, {n[0], n[1] + 1, n[2]}, {n[0], n[1], n[2] + 1}}};
    const std::array<const std::vector<double>*, 3> u = {&st.gas_u_x, &st.gas_u_y, &st.gas_u_z};
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const std::size_t c = static_cast<std::size_t>((k * n[1] + j) * n[0] + i);  // [k][j][i]
          // Copies of the solver's values: equal bits.
          ASSERT_EQ(g.p[c], st.gas_p.at(flat(n, i, j, k))) << i << " " << j << " " << k;
          ASSERT_EQ(g.eps[c], st.gas_eps_f_prev.at(flat(n, i, j, k))) << i << " " << j << " " << k;
          for (int d = 0; d < 3; ++d) {
            std::array<int, 3> hi = {i, j, k};
            ++hi[static_cast<std::size_t>(d)];
            const auto& e = faces[static_cast<std::size_t>(d)];
            const auto& v = *u[static_cast<std::size_t>(d)];
            // The mean of the cell's two faces (within an ulp, however it is rounded).
            ASSERT_DOUBLE_EQ(g.u[3 * c + static_cast<std::size_t>(d)],
                             0.5 * (v.at(flat(e, i, j, k)) + v.at(flat(e, hi[0], hi[1], hi[2]))))
                << i << " " << j << " " << k << " component " << d;
          }
        }
  }
  EXPECT_GE(matched, 4u);  // t = 0.005, 0.01, 0.015, 0.02
}

TEST(GasOutput, CatalogueBedPressureDropIsTheBottomLayerOfThePressureFieldOfTheSample) {
  const GasRun& r = gas_run();
  const auto rows = catalog::query_readonly(
      catalog::Catalog::default_path(r.root.path()),
      "SELECT time_s, bed_pressure_drop_Pa FROM psd_samples WHERE job_id = 'fluidized' "
      "ORDER BY sample_index");
  ASSERT_EQ(rows.rows.size(), 5u);
  std::map<double, double> by_time;
  for (const auto& row : rows.rows) {
    ASSERT_TRUE(std::holds_alternative<double>(row[1])) << "bed_pressure_drop_Pa is NULL";
    by_time.emplace(std::get<double>(row[0]), std::get<double>(row[1]));
  }
  // The mean of 12 pressures of about 1e5 Pa: its round-off is below 12 * 2^-52 * 1.1e5 = 3e-10 Pa.
  constexpr double kRoundOff = 1e-9;
  // At t = 0 the gas is at rest and hydrostatic from the outlet: the bottom layer's centres lie
  // L_z - h_z/2 below it, so the drop is rho_g g (L_z - h_z/2) (3.47 Pa here).
  const double lz = r.manifest["vessel"]["height_m"].get<double>();
  const double rho = r.manifest["gas"]["density_kg_m3"].get<double>();
  const double g = -r.manifest["gravity_m_s2"][2].get<double>();
  ASSERT_TRUE(by_time.count(0.0));
  EXPECT_NEAR(by_time.at(0.0), rho * g * (lz - 0.5 * lz / r.n[2]), kRoundOff);

  std::size_t matched = 0;
  for (const fs::path& ckpt : checkpoint::list_checkpoints(r.run / "checkpoints")) {
    const sim::SimState st = checkpoint::read_checkpoint(ckpt, "");
    const auto it = by_time.find(st.time_s);
    if (it == by_time.end()) continue;
    ++matched;
    EXPECT_NEAR(it->second, bed_drop_from_checkpoint(st.gas_p, r.n, r.outlet_pressure()), kRoundOff)
        << ckpt;
  }
  EXPECT_GE(matched, 4u);

  // The same from the gas snapshots: the mean of pressure_Pa[0] less their outlet pressure.
  for (const auto& [t, file] : gas_files_by_time(r.run)) {
    const GasFile gf = read_gas(file);
    double sum = 0.0;
    for (int c = 0; c < r.n[0] * r.n[1]; ++c) sum += gf.p[static_cast<std::size_t>(c)];
    ASSERT_TRUE(by_time.count(t)) << file;
    EXPECT_NEAR(by_time.at(t), sum / (r.n[0] * r.n[1]) - gf.outlet_Pa, kRoundOff) << file;
  }

  // status.json states the value of the final state, the last sample's.
  const auto status = nlohmann::json::parse(read_file(r.run / "status.json"));
  EXPECT_EQ(status["state"], "done");
  EXPECT_EQ(status["gas"]["bed_pressure_drop_Pa"].get<double>(), by_time.rbegin()->second);
}

TEST(GasOutput, AGasSceneWhoseCheckpointLacksTheGasIsNotResumedWithoutIt) {
  // Checkpoints leave out a group the scene does not have, and an absent group reads as empty;
  // a gas scene's checkpoint without /gas (past step 0) must not resume with the gas started
  // afresh as if nothing had happened.
  TempDir root("spoutdem-no-gas-group");
  const std::vector<std::string> args = {"run",    service_manifest("fluidized.json").string(),
                                         "--root", root.path().string(),
                                         "--set",  "/run/end_time_s=0.02"};
  ASSERT_EQ(cli(args).exit_code, 0);
  const fs::path newest = newest_checkpoint(root.path() / "runs" / "fluidized");
  {
    h5::Handle f = h5::file(H5Fopen(newest.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), newest.string());
    ASSERT_GE(H5Ldelete(f.get(), "gas", H5P_DEFAULT), 0);
  }
  const auto r = cli(args);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("has no gas (its checkpoint lacks /gas)"), std::string::npos) << r.output;
}

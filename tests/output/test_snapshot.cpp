// ParaView snapshots: the files hold the in_snapshot fields, and particles.xdmf is a well-formed
// XDMF 3 temporal collection whose every DataItem points at an existing dataset of the stated
// dimensions, with increasing times. Checked twice: in C++ with HDF5, and by
// tests/output/check_xdmf.py (xml.etree + h5py, Debian's /usr/bin/python3). The gas series: the
// solver's cell fields without ghosts and the face velocities at the cell centres, on a
// 3DCoRectMesh whose shape and spacing the files state too.
#include "spoutdem/output/snapshot.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <random>
#include <regex>
#include <sstream>

#include "spoutdem/checkpoint/h5.hpp"
#include "spoutdem/output/gas_snapshot.hpp"
#include "testutil/testutil.hpp"

namespace spoutdem::output {
namespace {

namespace fs = std::filesystem;
using testutil::TempDir;

particles::ParticleStore random_store(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  particles::ParticleStore p;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.id[i] = seed * 1000 + i;
    p.position[i] = {u(rng), u(rng), u(rng)};
    p.velocity[i] = {u(rng), u(rng), u(rng)};
    p.angular_velocity[i] = {u(rng), u(rng), u(rng)};
    p.diameter[i] = 1e-3 * (1.0 + u(rng));
    p.mass[i] = u(rng);
  }
  return p;
}

/// Dimensions of file:/dataset.
std::vector<hsize_t> dataset_dims(const fs::path& file, const std::string& dataset) {
  h5::silence_errors();
  h5::Handle f = h5::file(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), file.string());
  h5::Handle d = h5::dataset(H5Dopen2(f.get(), dataset.c_str(), H5P_DEFAULT), dataset);
  h5::Handle s = h5::dataspace(H5Dget_space(d.get()), dataset);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s.get())));
  H5Sget_simple_extent_dims(s.get(), dims.data(), nullptr);
  return dims;
}

std::vector<hsize_t> parse_dims(const std::string& text) {
  std::vector<hsize_t> out;
  std::istringstream in(text);
  for (hsize_t v = 0; in >> v;) out.push_back(v);
  return out;
}

struct IndexSummary {
  std::vector<double> times;
  std::size_t data_items = 0;
};

/// The C++ check: every DataItem's file:dataset exists with the stated Dimensions; returns the
/// times in order. Adds a failure for each mismatch.
IndexSummary check_index_in_cpp(const fs::path& xdmf) {
  const std::string text = testutil::read_file(xdmf);
  IndexSummary out;
  const std::regex item(R"re(<DataItem Dimensions="([^"]*)"[^>]*>([^<:]+):(/[^<]+)</DataItem>)re");
  for (std::sregex_iterator it(text.begin(), text.end(), item), end; it != end; ++it) {
    const fs::path file = xdmf.parent_path() / (*it)[2].str();
    EXPECT_TRUE(fs::exists(file)) << file;
    if (fs::exists(file)) {
      EXPECT_EQ(dataset_dims(file, (*it)[3]), parse_dims((*it)[1])) << (*it)[0];
    }
    ++out.data_items;
  }
  const std::regex time(R"re(<Time Value="([^"]+)"/>)re");
  for (std::sregex_iterator it(text.begin(), text.end(), time), end; it != end; ++it)
    out.times.push_back(std::stod((*it)[1]));
  return out;
}

/// Runs check_xdmf.py on the files (exit 77: h5py missing).
testutil::ProcessResult run_python_check(const std::vector<fs::path>& xdmfs, int grids) {
  std::vector<std::string> argv = {"/usr/bin/python3",
                                   (testutil::source_dir() / "tests/output/check_xdmf.py").string(),
                                   "--grids", std::to_string(grids)};
  for (const fs::path& x : xdmfs) argv.push_back(x.string());
  return testutil::run_process(argv);
}

#define EXPECT_PYTHON_CHECK_PASSES(xdmf, grids)                                      \
  do {                                                                               \
    if (!fs::exists("/usr/bin/python3")) GTEST_SKIP() << "/usr/bin/python3 missing"; \
    const testutil::ProcessResult r = run_python_check({xdmf}, grids);               \
    if (r.exit_code == 77) GTEST_SKIP() << r.output;                                 \
    EXPECT_EQ(r.exit_code, 0) << r.output;                                           \
  } while (0)

TEST(Snapshot, ThreeSnapshotsMakeAConsistentTemporalCollection) {
  TempDir run("snap");
  const std::vector<std::size_t> sizes = {10, 25, 7};
  const std::vector<double> times = {0.0, 0.5, 1.25};
  std::vector<particles::ParticleStore> stores;
  for (std::size_t k = 0; k < 3; ++k) {
    stores.push_back(random_store(sizes[k], k + 1));
    const fs::path p = write_snapshot(run.path(), k + 1, times[k], stores.back());
    EXPECT_EQ(p, run.path() / "snapshots" / snapshot_file_name(k + 1));
  }
  EXPECT_EQ(snapshot_file_name(1), "particles_000001.h5");
  const fs::path xdmf = run.path() / "snapshots" / "particles.xdmf";
  ASSERT_TRUE(fs::exists(xdmf));
  const std::string text = testutil::read_file(xdmf);
  EXPECT_NE(text.find(R"(<Grid Name="particles" GridType="Collection" CollectionType="Temporal">)"),
            std::string::npos);
  EXPECT_NE(text.find("particles_000002.h5:/position_m"), std::string::npos);
  EXPECT_NE(text.find(R"(<DataItem Dimensions="25" NumberType="UInt" Precision="8" Format="HDF">)"
                      "particles_000002.h5:/id"),
            std::string::npos);

  const IndexSummary s = check_index_in_cpp(xdmf);
  EXPECT_EQ(s.times, times);
  EXPECT_EQ(s.data_items, 3u * 4u);  // geometry + velocity, diameter, id per grid

  // The data are the store's, bit for bit; fields not in snapshots are left out.
  h5::silence_errors();
  const fs::path second = run.path() / "snapshots" / "particles_000002.h5";
  h5::Handle f = h5::file(H5Fopen(second.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open");
  h5::Handle d = h5::dataset(H5Dopen2(f.get(), "position_m", H5P_DEFAULT), "position_m");
  std::vector<Vec3> pos(25);
  ASSERT_GE(H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, pos.data()), 0);
  EXPECT_EQ(std::memcmp(pos.data(), stores[1].position.data(), 25 * sizeof(Vec3)), 0);
  EXPECT_EQ(h5::read_attribute<double>(f.get(), "time_s"), 0.5);
  EXPECT_EQ(H5Lexists(f.get(), "mass_kg", H5P_DEFAULT), 0);
  EXPECT_EQ(H5Lexists(f.get(), "angular_velocity_rad_s", H5P_DEFAULT), 0);

  EXPECT_PYTHON_CHECK_PASSES(xdmf, 3);
  // A scene without gas writes no gas series.
  EXPECT_FALSE(fs::exists(run.path() / "snapshots" / "gas.xdmf"));
  EXPECT_FALSE(fs::exists(run.path() / "snapshots" / snapshot_file_name(1, "gas")));
}

TEST(Snapshot, DropletsGetTheirOwnSeriesNextToTheParticles) {
  TempDir run("snap");
  for (std::uint64_t k = 0; k < 3; ++k) {
    spray::DropletStore d;
    for (std::uint64_t i = 0; i < 4 * k; ++i)
      d.push_back(100 * k + i, static_cast<std::int32_t>(i % 2), Vec3(0.01 * i, 0.0, 0.1 * k),
                  Vec3(0.0, 0.0, 2.0), 0.001 * i);
    write_snapshot(run.path(), k, 0.1 * k, random_store(5, k + 1), &d);
  }
  const fs::path xdmf = run.path() / "snapshots" / "droplets.xdmf";
  ASSERT_TRUE(fs::exists(xdmf));
  ASSERT_TRUE(fs::exists(run.path() / "snapshots" / snapshot_file_name(2, "droplets")));
  const std::string text = testutil::read_file(xdmf);
  EXPECT_NE(text.find(R"(<Grid Name="droplets" GridType="Collection" CollectionType="Temporal">)"),
            std::string::npos);
  EXPECT_NE(text.find(R"(NumberOfElements="8")"), std::string::npos);
  EXPECT_EQ(check_index_in_cpp(xdmf).times, (std::vector<double>{0.0, 0.1, 0.2}));
  EXPECT_EQ(dataset_dims(run.path() / "snapshots" / "droplets_000002.h5", "/position_m"),
            (std::vector<hsize_t>{8, 3}));
  // The particles' index is unchanged by the droplets beside it.
  EXPECT_EQ(check_index_in_cpp(run.path() / "snapshots" / "particles.xdmf").times,
            (std::vector<double>{0.0, 0.1, 0.2}));
  EXPECT_PYTHON_CHECK_PASSES(xdmf, 3);
}

TEST(Snapshot, RewrittenIndexOverwritesAndEmptySnapshotsWork) {
  TempDir run("snap");
  write_snapshot(run.path(), 1, 0.1, random_store(5, 1));
  write_snapshot(run.path(), 2, 0.2, random_store(6, 2));
  write_snapshot(run.path(), 3, 0.3, random_store(7, 3));
  // A resume from before snapshot 2 writes it again, with another state.
  write_snapshot(run.path(), 2, 0.2, random_store(0, 9));
  const fs::path xdmf = run.path() / "snapshots" / "particles.xdmf";
  const IndexSummary s = check_index_in_cpp(xdmf);
  EXPECT_EQ(s.times, (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(dataset_dims(run.path() / "snapshots" / "particles_000002.h5", "/position_m"),
            (std::vector<hsize_t>{0, 3}));
  EXPECT_NE(testutil::read_file(xdmf).find(R"(NumberOfElements="0")"), std::string::npos);
  // No temporaries left.
  for (const auto& e : fs::directory_iterator(run.path() / "snapshots"))
    EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
  EXPECT_PYTHON_CHECK_PASSES(xdmf, 3);
}

TEST(Snapshot, IndexCanBeRegeneratedAndSkipsUnreadableFiles) {
  TempDir run("snap");
  write_snapshot(run.path(), 4, 2.0, random_store(3, 4));
  write_snapshot(run.path(), 7, 3.5, random_store(4, 7));
  const fs::path dir = run.path() / "snapshots";
  testutil::write_file(dir / "particles_000005.h5", "not HDF5");
  fs::remove(dir / "particles.xdmf");
  const fs::path xdmf = write_xdmf_index(dir);
  EXPECT_EQ(xdmf, dir / "particles.xdmf");
  const IndexSummary s = check_index_in_cpp(xdmf);
  EXPECT_EQ(s.times, (std::vector<double>{2.0, 3.5}));
  EXPECT_PYTHON_CHECK_PASSES(xdmf, 2);
}

TEST(Snapshot, PythonCheckerRejectsAWrongIndex) {
  TempDir run("snap");
  write_snapshot(run.path(), 1, 0.1, random_store(5, 1));
  write_snapshot(run.path(), 2, 0.2, random_store(6, 2));
  const fs::path xdmf = run.path() / "snapshots" / "particles.xdmf";
  const std::string good = testutil::read_file(xdmf);
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  if (!fs::exists("/usr/bin/python3")) GTEST_SKIP() << "/usr/bin/python3 missing";
  const std::vector<std::string> broken = {
      replaced(R"(Dimensions="6 3")", R"(Dimensions="7 3")"),          // wrong dimensions
      replaced(":/velocity_m_s", ":/velocity"),                        // missing dataset
      replaced("particles_000002.h5:/id", "particles_000003.h5:/id"),  // missing file
      replaced(R"(<Time Value="0.20000000000000001"/>)", R"(<Time Value="0.05"/>)"),  // time
      replaced("</Domain>", ""),  // not well-formed
  };
  std::vector<fs::path> files;
  for (std::size_t i = 0; i < broken.size(); ++i) {
    files.push_back(xdmf.parent_path() / ("broken_" + std::to_string(i) + ".xdmf"));
    testutil::write_file(files.back(), broken[i]);
  }
  const testutil::ProcessResult r = run_python_check(files, 2);
  if (r.exit_code == 77) GTEST_SKIP() << r.output;
  EXPECT_EQ(r.exit_code, 1) << r.output;
  for (const fs::path& f : files)
    EXPECT_NE(r.output.find(f.string() + ": FAIL"), std::string::npos) << f << "\n" << r.output;
  EXPECT_EQ(run_python_check({xdmf}, 2).exit_code, 0);
  EXPECT_EQ(run_python_check({xdmf}, 3).exit_code, 1);  // grid count
}

// ---- the gas series
// -------------------------------------------------------------------------------

/// A 4 x 3 x 5 grid of unequal spacings (0.1, 0.01, 0.2 m) with distinct values in every interior
/// cell and face, and 1e30 in every ghost (a ghost read would show at once). The face velocity of
/// family d is the linear function velocity_at(d, face centre), so its mean over a cell's two faces
/// is velocity_at(d, cell centre) up to round-off.
struct GasFixture {
  grid::StaggeredGrid grid{grid::GridSpec{{4, 3, 5}, Vec3(0.4, 0.03, 1.0), {false, false, false}}};
  grid::Field p = grid.make_cell_field(1e30);
  grid::Field eps = grid.make_cell_field(1e30);
  grid::FaceFields u = grid.make_face_fields(1e30);
  static constexpr double kOutlet = 101325.0;

  static double velocity_at(int d, const Vec3& r) {
    return 1.0 + d + (2.0 + d) * r.x() + (3.0 - d) * r.y() - (5.0 + 2.0 * d) * r.z();
  }
  static double pressure_at(int i, int j, int k) { return 1.0e5 + 100.0 * i + 10.0 * j + k; }
  static double eps_at(int i, int j, int k) { return 0.4 + 0.01 * i + 0.001 * j + 0.05 * k; }

  explicit GasFixture(double shift = 0.0) {
    for (int k = 0; k < 5; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 4; ++i) {
          p(i, j, k) = pressure_at(i, j, k) + shift;
          eps(i, j, k) = eps_at(i, j, k);
        }
    for (int d = 0; d < 3; ++d) {
      const auto e = grid.face_extent(d);
      for (int k = 0; k < e[2]; ++k)
        for (int j = 0; j < e[1]; ++j)
          for (int i = 0; i < e[0]; ++i)
            u[static_cast<std::size_t>(d)](i, j, k) =
                velocity_at(d, grid.face_centre(d, i, j, k)) + shift;
    }
  }
  GasSnapshot sample() const { return sample_gas(grid, u, p, eps, kOutlet); }
};

std::vector<double> read_doubles(const fs::path& file, const std::string& dataset) {
  h5::silence_errors();
  h5::Handle f = h5::file(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), file.string());
  h5::Handle d = h5::dataset(H5Dopen2(f.get(), dataset.c_str(), H5P_DEFAULT), dataset);
  h5::Handle s = h5::dataspace(H5Dget_space(d.get()), dataset);
  std::vector<double> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s.get())));
  EXPECT_GE(H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), 0);
  return out;
}

TEST(GasSnapshot, SampledFieldsAreTheInteriorCellsAndTheCellCentredFaceMeans) {
  const GasFixture fx;
  const GasSnapshot g = fx.sample();
  EXPECT_EQ(g.cells, (std::array<int, 3>{4, 3, 5}));
  EXPECT_EQ(g.spacing_m, Vec3(fx.grid.h(0), fx.grid.h(1), fx.grid.h(2)));
  ASSERT_EQ(g.cell_count(), 60u);
  ASSERT_EQ(g.pressure_Pa.size(), 60u);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) {
        const std::size_t c = static_cast<std::size_t>(i + 4 * (j + 3 * k));
        EXPECT_EQ(g.pressure_Pa[c], GasFixture::pressure_at(i, j, k));  // copied
        EXPECT_EQ(g.eps_f[c], GasFixture::eps_at(i, j, k));
        const Vec3 r = fx.grid.cell_centre(i, j, k);
        for (int d = 0; d < 3; ++d) {
          // Linear in the face position: the mean of the two faces is the centre value; the
          // values are below 20, so a few ulps of round-off are below 1e-14.
          EXPECT_NEAR(g.velocity_m_s[c][d], GasFixture::velocity_at(d, r), 1e-13)
              << "cell " << i << " " << j << " " << k << " component " << d;
        }
      }
}

TEST(GasSnapshot, GasSeriesIsACoRectMeshOfTheSolverFieldsWithTheShapeStated) {
  TempDir run("snap");
  const std::vector<double> times = {0.0, 0.25, 0.5};
  for (std::size_t k = 0; k < times.size(); ++k) {
    const GasSnapshot g = GasFixture(static_cast<double>(k)).sample();
    write_snapshot(run.path(), k, times[k], random_store(3, k + 1), nullptr, &g);
  }
  const fs::path dir = run.path() / "snapshots";
  const fs::path xdmf = dir / "gas.xdmf";
  ASSERT_TRUE(fs::exists(xdmf));
  const std::string text = testutil::read_file(xdmf);
  EXPECT_NE(text.find(R"(<Grid Name="gas" GridType="Collection" CollectionType="Temporal">)"),
            std::string::npos);
  // Nodes (nz + 1, ny + 1, nx + 1); cell attributes (nz, ny, nx), the velocity with 3 components.
  EXPECT_NE(text.find(R"(<Topology TopologyType="3DCoRectMesh" Dimensions="6 4 5"/>)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(R"(<Attribute Name="pressure_Pa" AttributeType="Scalar" Center="Cell">)"),
            std::string::npos);
  EXPECT_NE(text.find(R"(<DataItem Dimensions="5 3 4 3" NumberType="Float" Precision="8" )"
                      R"(Format="HDF">gas_000002.h5:/velocity_m_s</DataItem>)"),
            std::string::npos);
  // ORIGIN_DXDYDZ in the order z, y, x, each spacing printed to round-trip.
  const GasFixture fx;
  const std::regex spacing(R"re(<DataItem Name="Spacing"[^>]*>([^<]*)</DataItem>)re");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, spacing));
  std::istringstream in(m[1].str());
  double hz = 0, hy = 0, hx = 0;
  in >> hz >> hy >> hx;
  EXPECT_EQ(hz, fx.grid.h(2));
  EXPECT_EQ(hy, fx.grid.h(1));
  EXPECT_EQ(hx, fx.grid.h(0));

  const IndexSummary s = check_index_in_cpp(xdmf);
  EXPECT_EQ(s.times, times);
  EXPECT_EQ(s.data_items, 3u * 3u);  // pressure, eps_f, velocity per grid

  // The file: the fields of snapshot 2 (shift 2) in C order (nz, ny, nx), its attributes.
  const fs::path file = dir / snapshot_file_name(2, "gas");
  EXPECT_EQ(dataset_dims(file, "/pressure_Pa"), (std::vector<hsize_t>{5, 3, 4}));
  EXPECT_EQ(dataset_dims(file, "/eps_f"), (std::vector<hsize_t>{5, 3, 4}));
  EXPECT_EQ(dataset_dims(file, "/velocity_m_s"), (std::vector<hsize_t>{5, 3, 4, 3}));
  const std::vector<double> p = read_doubles(file, "/pressure_Pa");
  const std::vector<double> eps = read_doubles(file, "/eps_f");
  const std::vector<double> u = read_doubles(file, "/velocity_m_s");
  const GasFixture two(2.0);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) {
        const std::size_t c = static_cast<std::size_t>((k * 3 + j) * 4 + i);  // [k][j][i]
        EXPECT_EQ(p[c], two.p(i, j, k));
        EXPECT_EQ(eps[c], two.eps(i, j, k));
        for (int d = 0; d < 3; ++d) {
          const grid::Field& f = two.u[static_cast<std::size_t>(d)];
          std::array<int, 3> hi = {i, j, k};
          ++hi[static_cast<std::size_t>(d)];
          EXPECT_EQ(u[3 * c + static_cast<std::size_t>(d)],
                    0.5 * (f(i, j, k) + f(hi[0], hi[1], hi[2])));
        }
      }
  const std::vector<double> z = read_doubles(file, "/z_m");
  ASSERT_EQ(z.size(), 5u);
  for (int k = 0; k < 5; ++k)
    EXPECT_DOUBLE_EQ(z[static_cast<std::size_t>(k)], fx.grid.cell_centre(0, 0, k).z());
  EXPECT_EQ(read_doubles(file, "/x_m").size(), 4u);
  EXPECT_EQ(read_doubles(file, "/y_m").size(), 3u);
  h5::Handle f = h5::file(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open");
  EXPECT_EQ(h5::read_attribute<double>(f.get(), "time_s"), 0.5);
  EXPECT_EQ(h5::read_attribute<std::uint64_t>(f.get(), "index"), 2u);
  EXPECT_EQ(h5::read_attribute<double>(f.get(), "outlet_pressure_Pa"), GasFixture::kOutlet);
  std::array<int, 3> cells{};
  h5::read_array_attribute(f.get(), "cells", H5T_NATIVE_INT, cells.data(), 3);
  EXPECT_EQ(cells, (std::array<int, 3>{4, 3, 5}));
  std::array<double, 3> h{}, origin{1, 1, 1};
  h5::read_array_attribute(f.get(), "spacing_m", H5T_NATIVE_DOUBLE, h.data(), 3);
  h5::read_array_attribute(f.get(), "origin_m", H5T_NATIVE_DOUBLE, origin.data(), 3);
  EXPECT_EQ(h, (std::array<double, 3>{fx.grid.h(0), fx.grid.h(1), fx.grid.h(2)}));
  EXPECT_EQ(origin, (std::array<double, 3>{0.0, 0.0, 0.0}));
  EXPECT_NE(h5::read_string_attribute(f.get(), "layout").find("(nz, ny, nx)"), std::string::npos);
  h5::Handle d = h5::dataset(H5Dopen2(f.get(), "pressure_Pa", H5P_DEFAULT), "pressure_Pa");
  EXPECT_EQ(h5::read_string_attribute(d.get(), "units"), "Pa");

  // The particles' index is untouched by the gas beside it; no droplets series appears.
  EXPECT_EQ(check_index_in_cpp(dir / "particles.xdmf").times, times);
  EXPECT_FALSE(fs::exists(dir / "droplets.xdmf"));
  EXPECT_PYTHON_CHECK_PASSES(xdmf, 3);
}

TEST(GasSnapshot, PythonCheckerRejectsAWrongGasIndex) {
  TempDir run("snap");
  for (std::uint64_t k = 1; k <= 2; ++k) {
    const GasSnapshot g = GasFixture().sample();
    write_snapshot(run.path(), k, 0.1 * static_cast<double>(k), random_store(2, k), nullptr, &g);
  }
  const fs::path xdmf = run.path() / "snapshots" / "gas.xdmf";
  const std::string good = testutil::read_file(xdmf);
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  if (!fs::exists("/usr/bin/python3")) GTEST_SKIP() << "/usr/bin/python3 missing";
  const std::vector<std::string> broken = {
      replaced(R"(Dimensions="6 4 5")", R"(Dimensions="6 5 4")"),  // nodes of another shape
      replaced(R"(AttributeType="Scalar" Center="Cell")",
               R"(AttributeType="Scalar" Center="Node")"),
      replaced(">0 0 0<", ">0 0 1<"),                                // origin not the file's
      replaced(R"(Dimensions="5 3 4 3")", R"(Dimensions="5 3 4")"),  // vector without components
  };
  std::vector<fs::path> files;
  for (std::size_t i = 0; i < broken.size(); ++i) {
    files.push_back(xdmf.parent_path() / ("broken_gas_" + std::to_string(i) + ".xdmf"));
    testutil::write_file(files.back(), broken[i]);
  }
  const testutil::ProcessResult r = run_python_check(files, 2);
  if (r.exit_code == 77) GTEST_SKIP() << r.output;
  EXPECT_EQ(r.exit_code, 1) << r.output;
  for (const fs::path& f : files)
    EXPECT_NE(r.output.find(f.string() + ": FAIL"), std::string::npos) << f << "\n" << r.output;
  EXPECT_EQ(run_python_check({xdmf}, 2).exit_code, 0);
}

TEST(GasSnapshot, AFailedGasWriteLosesNoEarlierSnapshot) {
  TempDir run("snap");
  const GasSnapshot g = GasFixture().sample();
  write_snapshot(run.path(), 1, 0.1, random_store(2, 1), nullptr, &g);
  const fs::path dir = run.path() / "snapshots";
  const std::string index_before = testutil::read_file(dir / "gas.xdmf");
  const std::string first_before = testutil::read_file(dir / snapshot_file_name(1, "gas"));
  // Snapshot 2's gas file cannot replace a non-empty folder of its name.
  fs::create_directories(dir / snapshot_file_name(2, "gas") / "blocker");
  try {
    write_snapshot(run.path(), 2, 0.2, random_store(2, 2), nullptr, &g);
    ADD_FAILURE() << "wrote over a folder";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("writing snapshot " +
                                         (dir / snapshot_file_name(2, "gas")).string() + " failed"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(testutil::read_file(dir / "gas.xdmf"), index_before);
  EXPECT_EQ(testutil::read_file(dir / snapshot_file_name(1, "gas")), first_before);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_NE(e.path().filename().string()[0], '.') << "temporary left behind: " << e.path();
  // The next index rewrite lists what is readable and leaves the folder out.
  write_snapshot(run.path(), 3, 0.3, random_store(2, 3), nullptr, &g);
  EXPECT_EQ(check_index_in_cpp(dir / "gas.xdmf").times, (std::vector<double>{0.1, 0.3}));
  EXPECT_PYTHON_CHECK_PASSES(dir / "gas.xdmf", 2);
}

TEST(Snapshot, UnwritableRunFolderGivesRuntimeError) {
  TempDir tmp("snap");
  const fs::path file = tmp.path() / "file";
  testutil::write_file(file, "x");
  try {
    write_snapshot(file, 1, 0.0, random_store(2, 1));
    ADD_FAILURE() << "wrote under a file";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("particles_000001.h5"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace spoutdem::output

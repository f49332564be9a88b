// The gas series of the snapshots: gas_<k>.h5 (layout in gas_snapshot.hpp) and gas.xdmf, a
// temporal collection of 3DCoRectMesh grids. XDMF lists a structured grid's axes slowest first:
// the topology's Dimensions are the node counts (nz + 1, ny + 1, nx + 1), and ORIGIN_DXDYDZ's two
// DataItems give the origin and the spacing in the order z, y, x (as ParaView's XDMF readers, old
// and new, read them); the cell-centred attributes are (nz, ny, nx) and, for the velocity,
// (nz, ny, nx, 3).
#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "series.hpp"
#include "spoutdem/checkpoint/h5.hpp"
#include "spoutdem/core/error.hpp"
#include "spoutdem/core/logging.hpp"
#include "spoutdem/output/gas_snapshot.hpp"
#include "spoutdem/output/snapshot.hpp"

namespace spoutdem::output {

namespace fs = std::filesystem;
using h5::check_status;
using h5::Handle;

GasSnapshot sample_gas(const grid::StaggeredGrid& grid, const grid::FaceFields& u,
                       const grid::Field& pressure, const grid::Field& eps_f,
                       double outlet_pressure_Pa) {
  GasSnapshot g;
  g.cells = grid.cells();
  g.spacing_m = Vec3(grid.h(0), grid.h(1), grid.h(2));
  g.outlet_pressure_Pa = outlet_pressure_Pa;
  SPOUTDEM_ASSERT(pressure.interior() == g.cells && eps_f.interior() == g.cells,
                  "gas snapshot: pressure and eps_f must be cell fields of the grid");
  for (int d = 0; d < 3; ++d)
    SPOUTDEM_ASSERT(u[static_cast<std::size_t>(d)].interior() == grid.face_extent(d),
                    "gas snapshot: velocity must be the grid's face fields");
  const std::size_t n = g.cell_count();
  g.pressure_Pa.reserve(n);
  g.eps_f.reserve(n);
  g.velocity_m_s.reserve(n);
  for (int k = 0; k < g.cells[2]; ++k)
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i) {
        g.pressure_Pa.push_back(pressure(i, j, k));
        g.eps_f.push_back(eps_f(i, j, k));
        Vec3 v;
        for (int d = 0; d < 3; ++d) {
          const grid::Field& f = u[static_cast<std::size_t>(d)];
          // Face i_d is cell i_d's low face, face i_d + 1 its high face.
          const std::size_t lo = f.index(i, j, k);
          const std::size_t hi = lo + static_cast<std::size_t>(f.stride(d));
          v[d] = 0.5 * (f[lo] + f[hi]);
        }
        g.velocity_m_s.push_back(v);
      }
  return g;
}

namespace {

constexpr const char* kLayout =
    "cell-centred gas fields without ghost layers, C order (nz, ny, nx): element [k][j][i] is "
    "cell (i, j, k), centred at origin_m + ((i + 1/2) h_x, (j + 1/2) h_y, (k + 1/2) h_z) with "
    "spacing_m = (h_x, h_y, h_z) and cells = (nx, ny, nz); velocity_m_s has a last axis "
    "(u_x, u_y, u_z), each the mean of the two staggered face values bounding the cell";

struct GasDataset {
  const char* name;
  const char* units;
  const char* description;
  bool vector;
};
constexpr std::array<GasDataset, 3> kFields = {{
    {"pressure_Pa", "Pa", "gas pressure (absolute) at the cell centre", false},
    {"eps_f", "1", "gas volume fraction (void fraction) of the cell that the last gas step used",
     false},
    {"velocity_m_s", "m/s",
     "gas velocity (u_x, u_y, u_z) at the cell centre, the mean of the two face values of each "
     "component",
     true},
}};

void write_dataset(hid_t file, const char* name, int rank, const hsize_t* dims, const void* data,
                   const char* units, const char* description, hid_t dcpl) {
  const std::string what = std::string("writing dataset /") + name;
  Handle space = h5::dataspace(H5Screate_simple(rank, dims, nullptr), what);
  Handle d = h5::dataset(
      H5Dcreate2(file, name, H5T_NATIVE_DOUBLE, space.get(), H5P_DEFAULT, dcpl, H5P_DEFAULT), what);
  hsize_t count = 1;
  for (int r = 0; r < rank; ++r) count *= dims[r];
  if (count > 0)
    check_status(H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), what);
  h5::write_string_attribute(d.get(), "units", units);
  h5::write_string_attribute(d.get(), "description", description);
}

h5::Image build_gas_file(const fs::path& name, std::uint64_t index, double time_s,
                         const GasSnapshot& g) {
  const std::size_t n = g.cell_count();
  SPOUTDEM_ASSERT(g.pressure_Pa.size() == n && g.eps_f.size() == n && g.velocity_m_s.size() == n,
                  "gas snapshot: every field needs one value per cell");
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  constexpr std::size_t kMetadataAllowance = 64 * 1024;
  const std::size_t bytes = 5 * n * sizeof(double) + kMetadataAllowance;
  return h5::build_image(name.string(), bytes, false, [&](hid_t f) {
    h5::write_attribute(f, "time_s", time_s);
    h5::write_attribute(f, "index", index);
    h5::write_array_attribute(f, "cells", H5T_NATIVE_INT, g.cells.data(), 3);
    const std::array<double, 3> origin = {0.0, 0.0, 0.0};
    h5::write_array_attribute(f, "origin_m", H5T_NATIVE_DOUBLE, origin.data(), 3);
    h5::write_array_attribute(f, "spacing_m", H5T_NATIVE_DOUBLE, g.spacing_m.data(), 3);
    h5::write_attribute(f, "outlet_pressure_Pa", g.outlet_pressure_Pa);
    h5::write_string_attribute(f, "layout", kLayout);
    const Handle dcpl = detail::snapshot_dataset_properties();
    const hsize_t dims[4] = {static_cast<hsize_t>(g.cells[2]), static_cast<hsize_t>(g.cells[1]),
                             static_cast<hsize_t>(g.cells[0]), 3};
    const std::array<const void*, kFields.size()> data = {g.pressure_Pa.data(), g.eps_f.data(),
                                                          g.velocity_m_s.data()};
    for (std::size_t q = 0; q < kFields.size(); ++q)
      write_dataset(f, kFields[q].name, kFields[q].vector ? 4 : 3, dims, data[q], kFields[q].units,
                    kFields[q].description, dcpl.get());
    constexpr const char* kAxis[3] = {"x_m", "y_m", "z_m"};
    for (int a = 0; a < 3; ++a) {
      std::vector<double> centres(static_cast<std::size_t>(g.cells[a]));
      for (std::size_t c = 0; c < centres.size(); ++c)
        centres[c] = (static_cast<double>(c) + 0.5) * g.spacing_m[a];
      const hsize_t len[1] = {centres.size()};
      const std::string description =
          std::string("cell-centre ") + "xyz"[a] + " coordinate of index " + "ijk"[a];
      write_dataset(f, kAxis[a], 1, len, centres.data(), "m", description.c_str(), dcpl.get());
    }
  });
}

/// One gas file as the index sees it.
struct GasEntry {
  std::string file_name;
  double time_s = 0.0;
  std::array<int, 3> cells = {0, 0, 0};
  std::array<double, 3> spacing_m = {0.0, 0.0, 0.0};
};

/// Reads the attributes and checks every field's shape; throws h5::Error or RuntimeError.
GasEntry inspect(const fs::path& file) {
  GasEntry e;
  e.file_name = file.filename().string();
  Handle f = h5::file(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "opening");
  e.time_s = h5::read_attribute<double>(f.get(), "time_s");
  h5::read_array_attribute(f.get(), "cells", H5T_NATIVE_INT, e.cells.data(), 3);
  h5::read_array_attribute(f.get(), "spacing_m", H5T_NATIVE_DOUBLE, e.spacing_m.data(), 3);
  for (int a = 0; a < 3; ++a)
    if (e.cells[a] < 1 || !(e.spacing_m[a] > 0.0))
      throw RuntimeError("attributes cells and spacing_m must be positive");
  for (const GasDataset& field : kFields) {
    Handle d = h5::dataset(H5Dopen2(f.get(), field.name, H5P_DEFAULT),
                           std::string("opening ") + field.name);
    Handle space = h5::dataspace(H5Dget_space(d.get()), std::string("shape of ") + field.name);
    const int want = field.vector ? 4 : 3;
    hsize_t dims[4] = {};
    const hsize_t expected[4] = {static_cast<hsize_t>(e.cells[2]), static_cast<hsize_t>(e.cells[1]),
                                 static_cast<hsize_t>(e.cells[0]), 3};
    bool ok = H5Sget_simple_extent_ndims(space.get()) == want &&
              H5Sget_simple_extent_dims(space.get(), dims, nullptr) == want;
    for (int r = 0; ok && r < want; ++r) ok = dims[r] == expected[r];
    if (!ok)
      throw RuntimeError(std::string("dataset ") + field.name +
                         " is not shaped (nz, ny, nx) as its attribute cells says");
  }
  return e;
}

std::string numbers(double a, double b, double c) {
  return detail::time_text(a) + " " + detail::time_text(b) + " " + detail::time_text(c);
}

std::string gas_xdmf(const std::vector<GasEntry>& entries) {
  std::string x = detail::xdmf_begin("gas");
  for (const GasEntry& e : entries) {
    const std::string stem = e.file_name.substr(0, e.file_name.size() - 3);
    const std::string cells = std::to_string(e.cells[2]) + " " + std::to_string(e.cells[1]) + " " +
                              std::to_string(e.cells[0]);
    const std::string nodes = std::to_string(e.cells[2] + 1) + " " +
                              std::to_string(e.cells[1] + 1) + " " + std::to_string(e.cells[0] + 1);
    x += "      <Grid Name=\"" + stem + "\" GridType=\"Uniform\">\n";
    x += "        <Time Value=\"" + detail::time_text(e.time_s) + "\"/>\n";
    x += "        <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" + nodes + "\"/>\n";
    x += "        <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n";
    x += "          <DataItem Name=\"Origin\" Dimensions=\"3\" NumberType=\"Float\" "
         "Precision=\"8\" Format=\"XML\">0 0 0</DataItem>\n";
    x += "          <DataItem Name=\"Spacing\" Dimensions=\"3\" NumberType=\"Float\" "
         "Precision=\"8\" Format=\"XML\">" +
         numbers(e.spacing_m[2], e.spacing_m[1], e.spacing_m[0]) + "</DataItem>\n";
    x += "        </Geometry>\n";
    for (const GasDataset& f : kFields) {
      x += "        <Attribute Name=\"" + std::string(f.name) + "\" AttributeType=\"" +
           (f.vector ? "Vector" : "Scalar") + "\" Center=\"Cell\">\n";
      x += "          <DataItem Dimensions=\"" + cells + (f.vector ? " 3" : "") +
           "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + e.file_name + ":/" + f.name +
           "</DataItem>\n";
      x += "        </Attribute>\n";
    }
    x += "      </Grid>\n";
  }
  return x + detail::xdmf_end();
}

}  // namespace

namespace detail {

void write_gas_file(const fs::path& dir, std::uint64_t index, double time_s,
                    const GasSnapshot& gas) {
  const fs::path file = dir / snapshot_file_name(index, "gas");
  std::optional<h5::Image> image;
  try {
    image = build_gas_file(temporary_for(file), index, time_s, gas);
  } catch (const RuntimeError& e) {
    throw RuntimeError("writing snapshot " + file.string() + " failed: " + e.what());
  }
  write_snapshot_image(file, *image);
}

std::optional<fs::path> write_gas_index(const fs::path& dir) {
  const auto files = series_files(dir, "gas");
  const fs::path index_path = dir / "gas.xdmf";
  std::error_code ec;
  if (files.empty() && !fs::exists(index_path, ec)) return std::nullopt;
  std::vector<GasEntry> entries;
  for (const auto& [index, file] : files) {
    try {
      entries.push_back(inspect(file));
    } catch (const RuntimeError& e) {
      log().warn("snapshot {} left out of {}: {}", file.string(), index_path.filename().string(),
                 e.what());
    }
  }
  write_index_text(index_path, gas_xdmf(entries));
  return index_path;
}

}  // namespace detail

}  // namespace spoutdem::output

// Snapshot files and their XDMF 3 indices, one series per store (particles, droplets), and the
// gas series beside them (gas_snapshot.cpp). Generic over SPOUTDEM_PARTICLE_FIELDS and
// SPOUTDEM_DROPLET_FIELDS: every field with in_snapshot == true is written and indexed
// (position_m as the geometry, the others as attributes), so a new snapshot field needs no change
// here.
#include "spoutdem/output/snapshot.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <optional>
#include <system_error>
#include <type_traits>
#include <vector>

#include "series.hpp"
#include "spoutdem/checkpoint/durable_file.hpp"
#include "spoutdem/checkpoint/h5.hpp"
#include "spoutdem/core/logging.hpp"

namespace spoutdem::output {

namespace fs = std::filesystem;
using h5::check_status;
using h5::Handle;

namespace {

constexpr std::string_view kGeometryField = "position_m";

/// How one element type is stored: `columns` values of an HDF5/XDMF number type.
struct Storage {
  hid_t h5_type;
  std::size_t columns;
  const char* number_type;  // XDMF NumberType
  std::size_t precision;    // bytes per value
};

template <class T>
Storage storage_of() {
  if constexpr (std::is_same_v<T, Vec3>) {
    static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
    return {H5T_NATIVE_DOUBLE, 3, "Float", 8};
  } else if constexpr (std::is_floating_point_v<T>) {
    return {h5::native_type<T>(), 1, "Float", sizeof(T)};
  } else if constexpr (std::is_unsigned_v<T>) {
    return {h5::native_type<T>(), 1, sizeof(T) == 1 ? "UChar" : "UInt", sizeof(T)};
  } else {
    return {h5::native_type<T>(), 1, sizeof(T) == 1 ? "Char" : "Int", sizeof(T)};
  }
}

struct SnapshotField {
  std::string name;
  Storage storage;
};

/// The in_snapshot fields of a store type, in declaration order.
template <class Store>
std::vector<SnapshotField> snapshot_fields() {
  std::vector<SnapshotField> out;
  const Store store;
  store.for_each_field([&](const particles::FieldInfo& f, const auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    if (f.in_snapshot) out.push_back({std::string(f.h5_name), storage_of<T>()});
  });
  return out;
}

/// The snapshot series: particles (always) and droplets (scenes with a spray).
struct Series {
  std::string_view name;  ///< file prefix, XDMF grid and index name
  std::vector<SnapshotField> fields;
};
const std::vector<Series>& all_series() {
  static const std::vector<Series> s = {{"particles", snapshot_fields<particles::ParticleStore>()},
                                        {"droplets", snapshot_fields<spray::DropletStore>()}};
  return s;
}

/// The snapshot file, built in memory (default, oldest object formats: readable by any ParaView).
template <class Store>
h5::Image build_snapshot(const fs::path& name, std::uint64_t index, double time_s, const Store& p) {
  std::size_t bytes = 0;
  p.for_each_field([&](const particles::FieldInfo& info, const auto& v) {
    if (info.in_snapshot) bytes += v.size() * sizeof(v[0]);
  });
  constexpr std::size_t kMetadataAllowance = 64 * 1024;
  return h5::build_image(name.string(), bytes + kMetadataAllowance, false, [&](hid_t f) {
    h5::write_attribute(f, "time_s", time_s);
    h5::write_attribute(f, "index", index);
    const Handle dcpl = detail::snapshot_dataset_properties();
    p.for_each_field([&](const particles::FieldInfo& info, const auto& v) {
      if (!info.in_snapshot) return;
      using T = typename std::decay_t<decltype(v)>::value_type;
      const Storage s = storage_of<T>();
      const std::string what = "writing dataset /" + std::string(info.h5_name);
      const hsize_t dims[2] = {v.size(), s.columns};
      Handle space = h5::dataspace(H5Screate_simple(s.columns > 1 ? 2 : 1, dims, nullptr), what);
      Handle d = h5::dataset(H5Dcreate2(f, std::string(info.h5_name).c_str(), s.h5_type,
                                        space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                             what);
      if (!v.empty())
        check_status(H5Dwrite(d.get(), s.h5_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), what);
    });
  });
}

/// One snapshot as the index sees it: its time and the row count of its fields.
struct Entry {
  std::string file_name;
  double time_s = 0.0;
  hsize_t rows = 0;
};

/// Reads time_s and checks every snapshot field's shape; throws h5::Error or RuntimeError.
Entry inspect(const fs::path& file, const std::vector<SnapshotField>& fields) {
  Entry e;
  e.file_name = file.filename().string();
  Handle f = h5::file(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "opening");
  e.time_s = h5::read_attribute<double>(f.get(), "time_s");
  bool first = true;
  for (const SnapshotField& field : fields) {
    Handle d =
        h5::dataset(H5Dopen2(f.get(), field.name.c_str(), H5P_DEFAULT), "opening " + field.name);
    Handle space = h5::dataspace(H5Dget_space(d.get()), "shape of " + field.name);
    hsize_t dims[2] = {};
    const int rank = H5Sget_simple_extent_ndims(space.get());
    const int want = field.storage.columns > 1 ? 2 : 1;
    if (rank != want || H5Sget_simple_extent_dims(space.get(), dims, nullptr) != want ||
        (want == 2 && dims[1] != field.storage.columns))
      throw RuntimeError("dataset " + field.name + " has an unexpected shape");
    if (first) e.rows = dims[0];
    if (dims[0] != e.rows) throw RuntimeError("datasets differ in length");
    first = false;
  }
  return e;
}

std::string data_item(const Entry& e, const SnapshotField& f) {
  std::string dims = std::to_string(e.rows);
  if (f.storage.columns > 1) dims += " " + std::to_string(f.storage.columns);
  return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + f.storage.number_type +
         "\" Precision=\"" + std::to_string(f.storage.precision) + "\" Format=\"HDF\">" +
         e.file_name + ":/" + f.name + "</DataItem>";
}

std::string xdmf_text(const std::vector<Entry>& entries, const std::vector<SnapshotField>& fields,
                      std::string_view grid_name) {
  std::string x = detail::xdmf_begin(grid_name);
  for (const Entry& e : entries) {
    const std::string stem = e.file_name.substr(0, e.file_name.size() - 3);
    x += "      <Grid Name=\"" + stem + "\" GridType=\"Uniform\">\n";
    x += "        <Time Value=\"" + detail::time_text(e.time_s) + "\"/>\n";
    x += "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" +
         std::to_string(e.rows) + "\" NodesPerElement=\"1\"/>\n";
    for (const SnapshotField& f : fields) {
      if (f.name != kGeometryField) continue;
      x += "        <Geometry GeometryType=\"XYZ\">\n          " + data_item(e, f) +
           "\n        </Geometry>\n";
    }
    for (const SnapshotField& f : fields) {
      if (f.name == kGeometryField) continue;
      x += "        <Attribute Name=\"" + f.name + "\" AttributeType=\"" +
           (f.storage.columns == 3 ? "Vector" : "Scalar") + "\" Center=\"Node\">\n          " +
           data_item(e, f) + "\n        </Attribute>\n";
    }
    x += "      </Grid>\n";
  }
  return x + detail::xdmf_end();
}

}  // namespace

std::string snapshot_file_name(std::uint64_t index, std::string_view series) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "_%06" PRIu64 ".h5", index);
  return std::string(series) + buf;
}

namespace detail {

std::optional<std::uint64_t> index_of(const std::string& name, std::string_view series) {
  const std::string kPrefix = std::string(series) + "_";
  constexpr std::string_view kSuffix = ".h5";
  if (name.size() < kPrefix.size() + 6 + kSuffix.size()) return std::nullopt;
  if (!name.starts_with(kPrefix) || !name.ends_with(kSuffix)) return std::nullopt;
  const std::string digits =
      name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
  if (digits.size() > 19 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  return std::stoull(digits);
}

std::vector<std::pair<std::uint64_t, fs::path>> series_files(const fs::path& dir,
                                                             std::string_view series) {
  std::vector<std::pair<std::uint64_t, fs::path>> files;
  std::error_code ec;
  for (const fs::directory_entry& d : fs::directory_iterator(dir, ec)) {
    const auto index = index_of(d.path().filename().string(), series);
    std::error_code type_ec;
    if (index && d.is_regular_file(type_ec)) files.emplace_back(*index, d.path());
  }
  if (ec) throw RuntimeError("cannot list " + dir.string() + ": " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

fs::path temporary_for(const fs::path& final_path) {
  return final_path.parent_path() /
         ("." + final_path.filename().string() + ".tmp-" + std::to_string(::getpid()));
}

void write_snapshot_image(const fs::path& file, const h5::Image& image) {
  try {
    checkpoint::write_file_atomically(file, temporary_for(file), image.data.get(), image.size,
                                      false);
  } catch (const RuntimeError& e) {
    throw RuntimeError("writing snapshot " + file.string() + " failed: " + e.what());
  }
}

void write_index_text(const fs::path& path, const std::string& text) {
  try {
    checkpoint::write_file_atomically(path, temporary_for(path), text.data(), text.size(), false);
  } catch (const RuntimeError& e) {
    throw RuntimeError("writing " + path.string() + " failed: " + e.what());
  }
}

std::string xdmf_begin(std::string_view grid_name) {
  return "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
         "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
         "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">\n"
         "  <Domain>\n"
         "    <Grid Name=\"" +
         std::string(grid_name) + "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
}

std::string xdmf_end() {
  return "    </Grid>\n  </Domain>\n</Xdmf>\n";
}

std::string time_text(double time_s) {
  char time[64];
  std::snprintf(time, sizeof time, "%.17g", time_s);  // round-trips the double
  return time;
}

Handle snapshot_dataset_properties() {
  Handle dcpl = h5::plist(H5Pcreate(H5P_DATASET_CREATE), "dataset creation properties");
  check_status(H5Pset_obj_track_times(dcpl.get(), false), "dataset creation properties");
  return dcpl;
}

}  // namespace detail

namespace {

/// Rewrites dir/<series>.xdmf from the series' files present; returns its path (none: no file
/// of the series and no index yet).
std::optional<fs::path> write_series_index(const fs::path& snapshot_dir, const Series& series) {
  SPOUTDEM_ASSERT(std::any_of(series.fields.begin(), series.fields.end(),
                              [](const SnapshotField& f) { return f.name == kGeometryField; }),
                  "position_m must be a snapshot field");
  const auto files = detail::series_files(snapshot_dir, series.name);
  const fs::path index_path = snapshot_dir / (std::string(series.name) + ".xdmf");
  std::error_code ex_ec;
  if (files.empty() && !fs::exists(index_path, ex_ec) && series.name != "particles")
    return std::nullopt;

  std::vector<Entry> entries;
  for (const auto& [index, file] : files) {
    try {
      entries.push_back(inspect(file, series.fields));
    } catch (const RuntimeError& e) {
      log().warn("snapshot {} left out of {}: {}", file.string(), index_path.filename().string(),
                 e.what());
    }
  }
  detail::write_index_text(index_path, xdmf_text(entries, series.fields, series.name));
  return index_path;
}

template <class Store>
void write_one(const fs::path& dir, std::string_view series, std::uint64_t index, double time_s,
               const Store& p) {
  const fs::path file = dir / snapshot_file_name(index, series);
  std::optional<h5::Image> image;
  try {
    image = build_snapshot(detail::temporary_for(file), index, time_s, p);
  } catch (const RuntimeError& e) {
    throw RuntimeError("writing snapshot " + file.string() + " failed: " + e.what());
  }
  detail::write_snapshot_image(file, *image);
}

}  // namespace

fs::path write_xdmf_index(const fs::path& snapshot_dir) {
  h5::silence_errors();
  fs::path particles_index;
  for (const Series& s : all_series()) {
    const auto path = write_series_index(snapshot_dir, s);
    if (s.name == "particles") particles_index = *path;
  }
  (void)detail::write_gas_index(snapshot_dir);
  return particles_index;
}

fs::path write_snapshot(const fs::path& run_dir, std::uint64_t index, double time_s,
                        const particles::ParticleStore& p, const spray::DropletStore* droplets,
                        const GasSnapshot* gas) {
  h5::silence_errors();
  SPOUTDEM_ASSERT(p.consistent(), "particle fields differ in length");
  const fs::path dir = run_dir / "snapshots";
  fs::path file = dir / snapshot_file_name(index);
  std::error_code ec, dir_ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, dir_ec))
    throw RuntimeError("writing snapshot " + file.string() + " failed: cannot create folder " +
                       dir.string() + (ec ? ": " + ec.message() : ""));
  write_one(dir, "particles", index, time_s, p);
  if (droplets != nullptr) {
    SPOUTDEM_ASSERT(droplets->consistent(), "droplet fields differ in length");
    write_one(dir, "droplets", index, time_s, *droplets);
  }
  if (gas != nullptr) detail::write_gas_file(dir, index, time_s, *gas);
  write_xdmf_index(dir);
  return file;
}

}  // namespace spoutdem::output

#include "spoutdem/checkpoint/h5.hpp"

#include <algorithm>
#include <array>
#include <vector>

namespace spoutdem::h5 {

void silence_errors() { (void)H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

namespace {
herr_t collect(unsigned /*n*/, const H5E_error2_t* e, void* client) {
  auto* out = static_cast<std::vector<std::string>*>(client);
  std::string entry = e->desc != nullptr ? e->desc : "";
  std::array<char, 256> minor{};
  H5E_type_t type{};
  if (H5Eget_msg(e->min_num, &type, minor.data(), minor.size()) > 0) {
    const std::string m = minor.data();
    if (entry.empty())
      entry = m;
    else if (entry.find(m) == std::string::npos)
      entry += " (" + m + ")";
  }
  if (!entry.empty() && std::find(out->begin(), out->end(), entry) == out->end())
    out->push_back(std::move(entry));
  return 0;
}
}  // namespace

std::string error_stack() {
  std::vector<std::string> entries;
  (void)H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, &collect, &entries);
  // The innermost entries say what went wrong (e.g. "... errno = 28, error message = 'No space
  // left on device'"); the outer ones only repeat which API call it was.
  constexpr std::size_t kMaxEntries = 3;
  std::string out;
  for (std::size_t i = 0; i < entries.size() && i < kMaxEntries; ++i) {
    if (i > 0) out += "; ";
    out += entries[i];
  }
  return out.empty() ? std::string("unknown HDF5 error") : out;
}

void fail(const std::string& what) {
  std::string stack = error_stack();
  (void)H5Eclear2(H5E_DEFAULT);
  throw Error(what + ": " + stack);
}

Handle string_type(std::size_t bytes) {
  Handle t = datatype(H5Tcopy(H5T_C_S1), "copying the string type");
  check_status(H5Tset_size(t.get(), std::max<std::size_t>(bytes, 1)), "sizing a string type");
  check_status(H5Tset_strpad(t.get(), H5T_STR_NULLPAD), "setting string padding");
  check_status(H5Tset_cset(t.get(), H5T_CSET_UTF8), "setting the string character set");
  return t;
}

void write_attribute(hid_t obj, const char* name, hid_t type, const void* value) {
  const std::string what = std::string("writing attribute ") + name;
  Handle space = dataspace(H5Screate(H5S_SCALAR), what);
  Handle attr = attribute(H5Acreate2(obj, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), what);
  check_status(H5Awrite(attr.get(), type, value), what);
}

void write_string_attribute(hid_t obj, const char* name, const std::string& value) {
  const std::string what = std::string("writing attribute ") + name;
  Handle type = string_type(value.size());
  std::string padded = value;
  padded.resize(std::max<std::size_t>(value.size(), 1), '\0');
  Handle space = dataspace(H5Screate(H5S_SCALAR), what);
  Handle attr =
      attribute(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), what);
  check_status(H5Awrite(attr.get(), type.get(), padded.data()), what);
}

bool has_attribute(hid_t obj, const char* name) {
  const htri_t r = H5Aexists(obj, name);
  if (r < 0) fail(std::string("looking for attribute ") + name);
  return r > 0;
}

namespace {
Handle open_scalar_attribute(hid_t obj, const char* name) {
  const std::string what = std::string("reading attribute ") + name;
  if (!has_attribute(obj, name)) throw Error(what + ": attribute missing");
  Handle attr = attribute(H5Aopen(obj, name, H5P_DEFAULT), what);
  Handle space = dataspace(H5Aget_space(attr.get()), what);
  if (H5Sget_simple_extent_type(space.get()) != H5S_SCALAR)
    throw Error(what + ": not a scalar attribute");
  return attr;
}
}  // namespace

void read_attribute(hid_t obj, const char* name, hid_t type, void* value) {
  Handle attr = open_scalar_attribute(obj, name);
  check_status(H5Aread(attr.get(), type, value), std::string("reading attribute ") + name);
}

std::string read_string_attribute(hid_t obj, const char* name) {
  const std::string what = std::string("reading attribute ") + name;
  Handle attr = open_scalar_attribute(obj, name);
  Handle type = datatype(H5Aget_type(attr.get()), what);
  if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) != 0)
    throw Error(what + ": not a fixed-length string");
  const std::size_t size = H5Tget_size(type.get());
  std::string value(size, '\0');
  check_status(H5Aread(attr.get(), type.get(), value.data()), what);
  while (!value.empty() && value.back() == '\0') value.pop_back();
  return value;
}

}  // namespace spoutdem::h5

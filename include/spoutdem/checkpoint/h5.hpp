// Thin RAII and error helpers over the HDF5 C API, shared by the checkpoint and snapshot writers.
// HDF5's automatic error printing is switched off; a failed call throws h5::Error whose message
// carries the innermost entries of HDF5's error stack (which include errno text for I/O failures).
// Only .cpp files that link HDF5 themselves include this header (it pulls in <hdf5.h>).
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>

#include "spoutdem/core/error.hpp"

namespace spoutdem::h5 {

/// A failed HDF5 call; what() = "<what we did>: <HDF5 error stack, innermost first>".
class Error : public RuntimeError {
 public:
  using RuntimeError::RuntimeError;
};

/// Switches HDF5's automatic error-stack printing off for the calling thread (idempotent).
void silence_errors();

/// The current thread's HDF5 error stack, innermost entry first, joined with "; " ("" if empty).
std::string error_stack();

/// Throws Error(what + ": " + error_stack()).
[[noreturn]] void fail(const std::string& what);

/// Returns id, or throws Error naming `what` if id < 0.
inline hid_t check(hid_t id, const std::string& what) {
  if (id < 0) fail(what);
  return id;
}
/// Throws Error naming `what` if status < 0.
inline void check_status(herr_t status, const std::string& what) {
  if (status < 0) fail(what);
}

/// Owns one HDF5 identifier and closes it with the matching H5?close function.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer, const std::string& what)
      : id_(check(id, what)), closer_(closer) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), closer_(o.closer_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
      closer_ = o.closer_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  /// Closes now and reports the status (H5Fclose can fail when the last writes reach the disk).
  herr_t close() {
    herr_t status = 0;
    if (id_ >= 0 && closer_ != nullptr) status = closer_(id_);
    id_ = H5I_INVALID_HID;
    return status;
  }

 private:
  void reset() { (void)close(); }
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

inline Handle file(hid_t id, const std::string& what) {
  return {id, &H5Fclose, what};
}
inline Handle group(hid_t id, const std::string& what) {
  return {id, &H5Gclose, what};
}
inline Handle dataset(hid_t id, const std::string& what) {
  return {id, &H5Dclose, what};
}
inline Handle dataspace(hid_t id, const std::string& what) {
  return {id, &H5Sclose, what};
}
inline Handle datatype(hid_t id, const std::string& what) {
  return {id, &H5Tclose, what};
}
inline Handle attribute(hid_t id, const std::string& what) {
  return {id, &H5Aclose, what};
}
inline Handle plist(hid_t id, const std::string& what) {
  return {id, &H5Pclose, what};
}

template <class T>
inline constexpr bool kAlwaysFalse = false;

/// The HDF5 native type of a C++ arithmetic type (compile error for anything else).
template <class T>
hid_t native_type() {
  if constexpr (std::is_same_v<T, double>)
    return H5T_NATIVE_DOUBLE;
  else if constexpr (std::is_same_v<T, float>)
    return H5T_NATIVE_FLOAT;
  else if constexpr (std::is_same_v<T, std::uint64_t>)
    return H5T_NATIVE_UINT64;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return H5T_NATIVE_INT64;
  else if constexpr (std::is_same_v<T, std::uint32_t>)
    return H5T_NATIVE_UINT32;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return H5T_NATIVE_INT32;
  else if constexpr (std::is_same_v<T, std::uint8_t>)
    return H5T_NATIVE_UINT8;
  else
    static_assert(kAlwaysFalse<T>, "no HDF5 type for this C++ type: add it to h5::native_type");
}

/// Writes a scalar attribute of native type `type` from `value`.
void write_attribute(hid_t obj, const char* name, hid_t type, const void* value);
template <class T>
void write_attribute(hid_t obj, const char* name, const T& value) {
  write_attribute(obj, name, native_type<T>(), &value);
}
/// Writes a one-dimensional attribute of `count` values of native type `type`.
void write_array_attribute(hid_t obj, const char* name, hid_t type, const void* values,
                           std::size_t count);
/// Reads a one-dimensional attribute of exactly `count` values, converting to `type` (throws Error
/// if absent, of another rank or of another length).
void read_array_attribute(hid_t obj, const char* name, hid_t type, void* values, std::size_t count);
/// Writes a fixed-length UTF-8 string attribute (NUL-padded; "" is stored as one NUL).
void write_string_attribute(hid_t obj, const char* name, const std::string& value);

bool has_attribute(hid_t obj, const char* name);
/// Reads a scalar attribute, converting to `type` (throws Error if absent or not scalar).
void read_attribute(hid_t obj, const char* name, hid_t type, void* value);
template <class T>
T read_attribute(hid_t obj, const char* name) {
  T value{};
  read_attribute(obj, name, native_type<T>(), &value);
  return value;
}
/// Reads a fixed-length string attribute (trailing NULs stripped).
std::string read_string_attribute(hid_t obj, const char* name);

/// A fixed-length UTF-8 string type of `bytes` bytes (at least 1), NUL-padded.
Handle string_type(std::size_t bytes);

struct FreeDeleter {
  void operator()(void* p) const noexcept;
};

/// The bytes of a finished (closed) HDF5 file.
struct Image {
  std::unique_ptr<std::byte, FreeDeleter> data;
  std::size_t size = 0;
};

/// Builds an HDF5 file in memory (core driver, no backing store): fill(file) writes its content,
/// the file is closed, and its buffer is taken over (file-image callbacks) instead of freed, so the
/// bytes are HDF5's own final, closed file with no copy. HDF5 never touches the disk: a full disk
/// cannot leave the library holding a half-written file open (HDF5 1.10 keeps a file whose final
/// flush failed open, with its descriptor and its disk space); the caller writes the bytes itself.
/// `name` must be unique among files open in the process; `size_hint` (bytes) sizes the buffer;
/// `checksummed_metadata` selects the v1.8+ object formats, whose metadata carry checksums.
Image build_image(const std::string& name, std::size_t size_hint, bool checksummed_metadata,
                  const std::function<void(hid_t file)>& fill);

}  // namespace spoutdem::h5

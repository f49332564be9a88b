#include "spoutdem/checkpoint/durable_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>

#include "spoutdem/core/error.hpp"
#include "spoutdem/core/fault.hpp"

namespace spoutdem::checkpoint {

namespace fs = std::filesystem;

namespace {
[[noreturn]] void fail(const std::string& what, int err) {
  throw RuntimeError(what + ": " + std::strerror(err));
}

/// Owns a descriptor; close() reports its status (close can report a deferred write error).
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  int close() {
    const int rc = ::close(fd_);
    fd_ = -1;
    return rc;
  }

 private:
  int fd_;
};

void write_all(int fd, const void* data, std::size_t size, const fs::path& file) {
  const auto* p = static_cast<const unsigned char*>(data);
  // At most 1 GiB per call: Linux writes at most 0x7ffff000 bytes at once anyway.
  constexpr std::size_t kMaxChunk = std::size_t{1} << 30;
  while (size > 0) {
    const ssize_t n = ::write(fd, p, std::min(size, kMaxChunk));
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write " + file.string(), errno);
    }
    if (n == 0) fail("write " + file.string(), EIO);
    p += n;
    size -= static_cast<std::size_t>(n);
  }
}
}  // namespace

void fsync_folder(const fs::path& dir) {
  Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (fd.get() < 0) fail("open folder " + dir.string(), errno);
  if (::fsync(fd.get()) != 0) fail("fsync folder " + dir.string(), errno);
}

void write_file_atomically(const fs::path& final_path, const fs::path& tmp, const void* data,
                           std::size_t size, bool durable) {
  std::error_code ec;
  fs::remove(tmp, ec);  // a leftover of a crashed process that had our pid
  try {
    Fd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644));
    if (fd.get() < 0) fail("create " + tmp.string(), errno);
    write_all(fd.get(), data, size, tmp);
    if (durable) fault_point("checkpoint_write");  // crash tests: written, not yet renamed
    if (durable && ::fsync(fd.get()) != 0) fail("fsync " + tmp.string(), errno);
    if (fd.close() != 0) fail("close " + tmp.string(), errno);
    if (std::rename(tmp.c_str(), final_path.c_str()) != 0)
      fail("rename " + tmp.string() + " to " + final_path.filename().string(), errno);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  if (durable)
    fsync_folder(final_path.has_parent_path() ? final_path.parent_path() : fs::path("."));
}

}  // namespace spoutdem::checkpoint

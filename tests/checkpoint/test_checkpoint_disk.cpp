// Checkpoint writes on a full disk (a tiny tmpfs, root only) and past RLIMIT_FSIZE (EFBIG): a
// clean RuntimeError naming the path and the cause, no temporary left, earlier checkpoints intact.
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>

#include "checkpoint_test_util.hpp"
#include "spoutdem/checkpoint/checkpoint.hpp"
#include "spoutdem/checkpoint/h5.hpp"
#include "testutil/testutil.hpp"

namespace spoutdem::checkpoint {
namespace {

namespace fs = std::filesystem;
using test::bitwise_equal;
using test::random_state;

const std::string kSha(64, 'c');

/// Names in dir that are not checkpoints (temporaries, anything else).
std::vector<std::string> non_checkpoints(const fs::path& dir) {
  const auto ckpts = list_checkpoints(dir);
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (std::find(ckpts.begin(), ckpts.end(), e.path()) == ckpts.end())
      out.push_back(e.path().filename().string());
  return out;
}

sim::SimState state_at(std::uint64_t step) {
  // 800 particles: 83 kB of field data, a file of about 100 kB; the third write runs out of space
  // in the middle of the data.
  sim::SimState s = random_state(800, step);
  s.step = step;
  return s;
}

class TmpfsMount {
 public:
  explicit TmpfsMount(const fs::path& at) : at_(at) {
    fs::create_directories(at);
    mounted_ = ::mount("tmpfs", at.c_str(), "tmpfs", 0, "size=256k") == 0;
    if (!mounted_) error_ = std::strerror(errno);
  }
  ~TmpfsMount() {
    if (mounted_) ::umount2(at_.c_str(), MNT_DETACH);
  }
  TmpfsMount(const TmpfsMount&) = delete;
  TmpfsMount& operator=(const TmpfsMount&) = delete;
  bool mounted() const { return mounted_; }
  const std::string& error() const { return error_; }

 private:
  fs::path at_;
  bool mounted_ = false;
  std::string error_;
};

TEST(CheckpointDisk, FullDiskGivesCleanErrorAndKeepsEarlierCheckpoints) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to mount a tmpfs";
  testutil::TempDir tmp("ckpt-full");
  const fs::path mnt = tmp.path() / "mnt";
  TmpfsMount tmpfs(mnt);
  if (!tmpfs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs: " << tmpfs.error();

  const fs::path dir = mnt / "checkpoints";
  std::vector<sim::SimState> written;
  std::string failure;
  std::uint64_t failed_step = 0;
  for (std::uint64_t step = 1; step <= 10 && failure.empty(); ++step) {
    const sim::SimState s = state_at(step);
    try {
      write_checkpoint(dir, s, kSha, "{}", 100);
      written.push_back(s);
    } catch (const CorruptCheckpoint& e) {
      FAIL() << "a write failure must not be reported as corruption: " << e.what();
    } catch (const RuntimeError& e) {
      failure = e.what();
      failed_step = step;
    }
  }
  ASSERT_FALSE(failure.empty()) << "256 kB tmpfs never filled up";
  std::cout << "after " << written.size() << " checkpoints: " << failure << "\n";
  ASSERT_GE(written.size(), 1u);
  EXPECT_NE(failure.find((dir / checkpoint_file_name(failed_step)).string()), std::string::npos)
      << failure;
  EXPECT_NE(failure.find("No space left on device"), std::string::npos) << failure;
  EXPECT_EQ(non_checkpoints(dir), std::vector<std::string>{}) << "temporary left behind";
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0) << "HDF5 objects leaked";

  const auto files = list_checkpoints(dir);
  ASSERT_EQ(files.size(), written.size());
  for (std::size_t i = 0; i < files.size(); ++i)
    EXPECT_TRUE(bitwise_equal(read_checkpoint(files[i], kSha), written[i])) << files[i];
  const auto loaded = load_newest_valid(dir, kSha);
  ASSERT_TRUE(loaded.has_value());
  EXPECT_TRUE(bitwise_equal(loaded->state, written.back()));

  // The failed write's space was released (no descriptor leaked): freeing one checkpoint lets the
  // same write succeed.
  fs::remove(files.front());
  EXPECT_NO_THROW(write_checkpoint(dir, state_at(failed_step), kSha, "{}", 100));
}

/// Outcomes of the EFBIG child, as exit codes.
enum ChildOutcome : int {
  kCleanError = 0,
  kWroteAnyway = 10,
  kMessageLacksPath = 11,
  kMessageLacksCause = 12,
  kOtherException = 13
};

TEST(CheckpointDisk, FileSizeLimitGivesCleanError) {
  testutil::TempDir tmp("ckpt-fsize");
  const fs::path dir = tmp.path() / "checkpoints";
  fs::create_directories(dir);
  const sim::SimState s = state_at(3);
  std::fflush(nullptr);
  std::cout.flush();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // write(2) then fails with EFBIG instead of killing us
    const rlimit limit{32 * 1024, 32 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    int outcome = kCleanError;
    try {
      write_checkpoint(dir, s, kSha, "{}", 3);
      outcome = kWroteAnyway;
    } catch (const RuntimeError& e) {
      const std::string m = e.what();
      std::fprintf(stderr, "child: %s\n", m.c_str());
      if (m.find((dir / checkpoint_file_name(3)).string()) == std::string::npos)
        outcome = kMessageLacksPath;
      else if (m.find("File too large") == std::string::npos)
        outcome = kMessageLacksCause;
    } catch (...) {
      outcome = kOtherException;
    }
    std::fflush(nullptr);
    ::_exit(outcome);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "child killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), kCleanError)
      << "10 wrote anyway, 11 message lacks the path, 12 lacks 'File too large', 13 other";
  EXPECT_EQ(non_checkpoints(dir), std::vector<std::string>{}) << "temporary left behind";
  EXPECT_TRUE(list_checkpoints(dir).empty());
}

}  // namespace
}  // namespace spoutdem::checkpoint

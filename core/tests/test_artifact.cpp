#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <fstream>

#include "mspipe/artifact.hpp"
#include "mspipe/error.hpp"
#include "test_support.hpp"

using namespace mspipe;
namespace fs = std::filesystem;

namespace {
std::size_t files_in(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}
}  // namespace

TEST(AtomicFile, AppearsOnlyOnCommit) {
  const fs::path dir = mspipe::testing::temp_dir("atomic");
  const fs::path target = dir / "sub" / "traj.txt";
  {
    AtomicFile f(target);
    f.stream() << "1 2 3\n";
    EXPECT_FALSE(fs::exists(target));
    f.commit();
  }
  ASSERT_TRUE(fs::exists(target));
  std::ifstream in(target);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "1 2 3");
  EXPECT_EQ(files_in(dir / "sub"), 1u);  // no temporary left
}

TEST(AtomicFile, AbandonedWriteLeavesNothingAndKeepsOldFile) {
  const fs::path dir = mspipe::testing::temp_dir("atomic-abandon");
  const fs::path target = dir / "metrics.json";
  write_file_atomically(target, "old");
  {
    AtomicFile f(target);
    f.stream() << "half of the new cont";
  }  // destroyed without commit: e.g. an exception while writing
  std::ifstream in(target);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(s, "old");
  EXPECT_EQ(files_in(dir), 1u);
}

TEST(AtomicPath, KeepsExtensionForFormatSniffingWriters) {
  const fs::path dir = mspipe::testing::temp_dir("atomic-path");
  AtomicPath p(dir / "cloud.ply");
  EXPECT_EQ(p.temp_path().extension(), ".ply");
  EXPECT_EQ(p.temp_path().parent_path(), dir);
  EXPECT_THROW(p.commit(), Error);  // nothing written
  std::ofstream(p.temp_path()) << "ply\n";
  p.commit();
  EXPECT_TRUE(fs::exists(dir / "cloud.ply"));
}

// Issue 24: a failed write said "write failed" (disk full) or named the hidden
// temporary file (an unwritable folder), never why.
TEST(AtomicFile, FailuresNameTheFinalFileAndTheReason) {
  const fs::path dir = mspipe::testing::temp_dir("artifact-errors");
  // A final name of 250 characters: its temporary name is too long to create.
  const fs::path longname = dir / (std::string(245, 'n') + ".json");
  try {
    write_file_atomically(longname, "{}");
    FAIL() << "wrote " << longname;
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("cannot write " + longname.string() + ": File name too long", 0), 0u) << m;
  }
  // A full disk, as the file-size limit makes it (EFBIG rather than ENOSPC, the same path through the code).
  struct rlimit old {};
  ::getrlimit(RLIMIT_FSIZE, &old);
  const auto previous = std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message;
  try {
    write_file_atomically(dir / "big.bin", std::string(1 << 20, 'x'));
  } catch (const Error& e) {
    message = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
  EXPECT_NE(message.find("write failed for " + (dir / "big.bin").string() + ": File too large"), std::string::npos)
      << message;
  EXPECT_FALSE(fs::exists(dir / "big.bin"));
}

#include <gtest/gtest.h>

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

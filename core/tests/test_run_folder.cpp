// The run folder (`--out`) as the contract describes it: one run at a time,
// the previous run's outputs replaced whole, a killed run's leftovers removed,
// and nothing removed that no run recorded.
#include <gtest/gtest.h>

#include <fstream>

#include "mspipe/error.hpp"
#include "mspipe/runtime/run_folder.hpp"
#include "test_support.hpp"

using namespace mspipe;
namespace fs = std::filesystem;

namespace {
void touch(const fs::path& file, const std::string& text = "x\n") {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}
std::string read(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
}  // namespace

TEST(RunFolder, ASecondTakerIsRefusedNamingTheHolder) {
  const fs::path dir = mspipe::testing::temp_dir("run-folder-lock") / "out";
  RunFolder first(dir);
  try {
    RunFolder second(dir);
    FAIL() << "a second run was allowed into " << dir;
  } catch (const DataError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(dir.string() + ": the output folder is in use by another mspipe run (pid " +
                        std::to_string(::getpid())),
              std::string::npos)
        << what;
  }
}

TEST(RunFolder, TheLockEndsWithItsHolder) {
  const fs::path dir = mspipe::testing::temp_dir("run-folder-release") / "out";
  { RunFolder first(dir); }
  EXPECT_NO_THROW(RunFolder second(dir));
}

TEST(RunFolder, ReplacesTheRecordedOutputsOfThePreviousRunOnly) {
  const fs::path dir = mspipe::testing::temp_dir("run-folder-replace") / "out";
  touch(dir / "notes.txt");  // the user's own file, before any run
  {
    RunFolder first(dir);
    first.replace_previous_outputs();
    first.record("trajectory.txt");
    first.record("masks/a.png");  // the first component is the output
    first.record("masks/b.png");
    touch(dir / "trajectory.txt");
    touch(dir / "masks" / "a.png");
    touch(dir / "masks" / "b.png");
    EXPECT_EQ(first.foreign_entries(), std::vector<std::string>{"notes.txt"});
  }
  const std::string record = read(dir / RunFolder::kRecordName);
  EXPECT_NE(record.find("out trajectory.txt\nout masks\n"), std::string::npos) << record;

  RunFolder second(dir);
  EXPECT_EQ(second.previous_outputs(), (std::vector<std::string>{"trajectory.txt", "masks"}));
  EXPECT_TRUE(fs::exists(dir / "trajectory.txt"));  // until the run starts
  EXPECT_EQ(second.previous_output_holding(dir / "masks" / "a.png"), "masks");
  EXPECT_EQ(second.previous_output_holding(dir / "masks"), "masks");
  EXPECT_EQ(second.previous_output_holding(dir / "masksx"), "");
  EXPECT_EQ(second.previous_output_holding(dir / "notes.txt"), "");
  second.replace_previous_outputs();
  EXPECT_EQ(second.removed_outputs(), (std::vector<std::string>{"trajectory.txt", "masks"}));
  EXPECT_FALSE(fs::exists(dir / "trajectory.txt"));
  EXPECT_FALSE(fs::exists(dir / "masks"));
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
  EXPECT_EQ(second.foreign_entries(), std::vector<std::string>{"notes.txt"});
}

TEST(RunFolder, AKilledRunsRecordAndLeftoversAreCleanedUp) {
  const fs::path dir = mspipe::testing::temp_dir("run-folder-killed") / "out";
  // What a killed run leaves: its record (entries written before the kill),
  // a half-written artifact, a recorder's temporary folder, a temporary file
  // in a subfolder.
  touch(dir / RunFolder::kRecordName, "mspipe-run 1\npid 99999\nstarted 2026-12-24T10:00:00Z\nout big\n");
  touch(dir / "big" / "frame.png");
  touch(dir / ".report.partial-99999-0.txt");
  touch(dir / ".recording.partial-99999" / "rgb" / "1.png");
  touch(dir / "sub" / ".x.partial-99999-3.ply");
  touch(dir / "sub" / "kept.ply");
  RunFolder next(dir);
  EXPECT_EQ(next.removed_leftovers().size(), 3u);
  EXPECT_EQ(next.previous_outputs(), std::vector<std::string>{"big"});
  // Killed again before the run started: the next one still knows "big".
  EXPECT_NE(read(dir / RunFolder::kRecordName).find("out big\n"), std::string::npos);
  next.replace_previous_outputs();
  EXPECT_EQ(next.removed_outputs(), std::vector<std::string>{"big"});
  EXPECT_FALSE(fs::exists(dir / "big"));
  EXPECT_FALSE(fs::exists(dir / ".report.partial-99999-0.txt"));
  EXPECT_FALSE(fs::exists(dir / ".recording.partial-99999"));
  EXPECT_FALSE(fs::exists(dir / "sub" / ".x.partial-99999-3.ply"));
  EXPECT_TRUE(fs::exists(dir / "sub" / "kept.ply"));  // not recorded by any run: left alone
  const std::string record = read(dir / RunFolder::kRecordName);
  EXPECT_EQ(record.find("out big"), std::string::npos) << record;
  EXPECT_NE(record.find("pid " + std::to_string(::getpid())), std::string::npos) << record;
}

TEST(RunFolder, ADamagedRecordNeverRemovesAnythingOutsideTheFolder) {
  const fs::path root = mspipe::testing::temp_dir("run-folder-damaged");
  const fs::path dir = root / "out";
  touch(root / "precious.txt");
  touch(dir / "inner" / "keep.txt");
  touch(dir / RunFolder::kRecordName,
        "mspipe-run 1\nout ../precious.txt\nout /\nout inner/keep.txt\nout ..\nout .\nout " +
            std::string(RunFolder::kRecordName) + "\n");
  RunFolder next(dir);
  next.replace_previous_outputs();
  EXPECT_TRUE(next.removed_outputs().empty());
  EXPECT_TRUE(fs::exists(root / "precious.txt"));
  EXPECT_TRUE(fs::exists(dir / "inner" / "keep.txt"));
}

TEST(RunFolder, ARunFolderNestedInsideIsNotSwept) {
  const fs::path dir = mspipe::testing::temp_dir("run-folder-nested") / "out";
  touch(dir / "nested" / RunFolder::kRecordName, "mspipe-run 1\n");
  touch(dir / "nested" / ".t.partial-1-0.txt");  // belongs to the nested folder's runs
  RunFolder outer(dir);
  EXPECT_TRUE(outer.removed_leftovers().empty());
  EXPECT_TRUE(fs::exists(dir / "nested" / ".t.partial-1-0.txt"));
}

TEST(RunFolder, PartialLeftoverNames) {
  EXPECT_TRUE(is_partial_leftover_name(".metrics.partial-123-0.json"));
  EXPECT_TRUE(is_partial_leftover_name(".rec.partial-77"));
  EXPECT_FALSE(is_partial_leftover_name("metrics.partial-123-0.json"));  // not hidden: not ours
  EXPECT_FALSE(is_partial_leftover_name(".partial-notes"));
  EXPECT_FALSE(is_partial_leftover_name(".a.partial-"));
  EXPECT_FALSE(is_partial_leftover_name(".mspipe-run"));
}

TEST(RunFolder, AFolderThatCannotBeCreatedSaysWhy) {
  const fs::path root = mspipe::testing::temp_dir("run-folder-file");
  touch(root / "file");
  try {
    RunFolder f(root / "file" / "out");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find((root / "file" / "out").string() + ": cannot create the output folder: "),
              std::string::npos)
        << e.what();
  }
}

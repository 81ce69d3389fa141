// The output folder of one run (`--out`), as the contract promises it: two
// runs never write into one folder at the same time (the second is refused),
// a run replaces the outputs of the run before it whole, and it removes the
// temporary leftovers (".NAME.partial-PID...") of a run that was killed.
//
// The folder holds a hidden record, `.mspipe-run`, locked (flock) while a run
// uses the folder and listing the top-level entries that run wrote. The lock
// ends with the process, however it ends; the record is appended to as soon
// as a stage asks for an artifact, so a killed run's outputs are known to the
// next run. Only recorded entries are ever removed: files that no mspipe run
// wrote (or that a run before the record existed wrote) are left as they are
// and named by foreign_entries().
#pragma once

#include <filesystem>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "mspipe/export.hpp"

namespace mspipe {

class MSPIPE_API RunFolder {
 public:
  /// The record's file name inside the folder.
  static constexpr const char* kRecordName = ".mspipe-run";

  /// Creates `dir` if needed and takes it: locks the record, reads the
  /// entries the previous run recorded and removes every temporary leftover.
  /// Throws DataError naming the folder and the reason when another process
  /// holds it or it cannot be created or written.
  explicit RunFolder(std::filesystem::path dir);
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;
  ~RunFolder();  ///< releases the lock

  const std::filesystem::path& path() const { return dir_; }

  /// The top-level entries the previous run in this folder recorded (also a
  /// killed one: it recorded each entry before writing it).
  const std::vector<std::string>& previous_outputs() const { return previous_; }
  /// The previous output that holds `file` (an absolute path), or "": a run
  /// must not replace what it is about to read.
  std::string previous_output_holding(const std::filesystem::path& file) const;
  /// Removes the previous outputs, all of them, and starts this run's record.
  /// Throws DataError naming an entry that cannot be removed.
  void replace_previous_outputs();

  /// Notes that this run writes `relative` (a path inside the folder; its
  /// first component is recorded). Thread-safe; written to the record at once
  /// (after replace_previous_outputs(), which writes what came before).
  /// Throws DataError if the record cannot be written.
  void record(const std::filesystem::path& relative);

  /// What was removed: the previous run's entries (replace_previous_outputs)
  /// and the temporary leftovers of killed writers (names relative to the folder).
  const std::vector<std::string>& removed_outputs() const { return removed_outputs_; }
  const std::vector<std::string>& removed_leftovers() const { return removed_leftovers_; }

  /// Visible top-level entries this run did not record: not outputs of this
  /// run, and not recorded by an earlier one (user files, or a run of an
  /// mspipe older than the record), sorted.
  std::vector<std::string> foreign_entries() const;

 private:
  void rewrite_record(const std::vector<std::string>& entries);

  std::filesystem::path dir_;
  int fd_ = -1;
  mutable std::mutex mutex_;
  std::set<std::string> recorded_;
  std::vector<std::string> previous_;
  bool started_ = false;  ///< replace_previous_outputs() done: this run's record is being written
  std::vector<std::string> removed_outputs_;
  std::vector<std::string> removed_leftovers_;
};

/// True for the hidden temporary names AtomicPath and recorders use
/// (".NAME.partial-PID" with an optional "-N" and extension).
MSPIPE_API bool is_partial_leftover_name(const std::string& file_name);

}  // namespace mspipe

// Artifacts appear whole or not at all: write to a hidden temporary name in
// the same folder, then rename over the final name (atomic on POSIX). A run
// interrupted or killed mid-write never leaves a half-written file under the
// final name; a writer destroyed without commit() removes its temporary file.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "mspipe/export.hpp"

namespace mspipe {

/// For libraries that write to a path themselves (cv::imwrite, pcl::io): write
/// to temp_path(), which keeps the final extension, then commit().
class MSPIPE_API AtomicPath {
 public:
  explicit AtomicPath(std::filesystem::path final_path);
  AtomicPath(const AtomicPath&) = delete;
  AtomicPath& operator=(const AtomicPath&) = delete;
  ~AtomicPath();

  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& final_path() const { return final_; }
  /// Renames the temporary file to the final name. Throws Error if it is missing.
  void commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

/// A text or binary file written through a stream.
///   AtomicFile f(ctx.artifact_path("trajectory.txt"));
///   f.stream() << ...;
///   f.commit();
class MSPIPE_API AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path final_path, std::ios::openmode mode = std::ios::out);
  std::ofstream& stream() { return stream_; }
  /// Flushes, checks the stream, closes and renames. Throws Error on a write failure.
  void commit();
  const std::filesystem::path& final_path() const { return path_.final_path(); }

 private:
  AtomicPath path_;
  std::ofstream stream_;
};

/// Writes `contents` to `path` atomically.
MSPIPE_API void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

}  // namespace mspipe

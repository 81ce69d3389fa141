#include "mspipe/artifact.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "mspipe/error.hpp"

namespace mspipe {

namespace fs = std::filesystem;

namespace {
std::atomic<unsigned> g_counter{0};

// ".name.partial-PID-N.ext": hidden, unique per writer, same folder (so the
// rename stays on one file system) and same extension (libraries that pick the
// format from the extension still work).
fs::path temp_name_for(const fs::path& final_path) {
  const std::string unique = ".partial-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter++);
  fs::path name = "." + final_path.stem().string() + unique + final_path.extension().string();
  return final_path.parent_path() / name;
}
// The reason of the last failed system call ("No space left on device",
// "Permission denied"): a stream only says that it failed.
std::string reason(int err) { return err ? std::strerror(err) : "unknown reason"; }
}  // namespace

AtomicPath::AtomicPath(fs::path final_path) : final_(std::move(final_path)), temp_(temp_name_for(final_)) {
  if (!final_.parent_path().empty()) {
    std::error_code ec;
    fs::create_directories(final_.parent_path(), ec);
    if (ec) throw Error("cannot create folder " + final_.parent_path().string() + ": " + ec.message());
  }
}

AtomicPath::~AtomicPath() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicPath::commit() {
  std::error_code ec;
  if (!fs::exists(temp_, ec)) throw Error("nothing was written for " + final_.string());
  fs::rename(temp_, final_, ec);
  if (ec) throw Error("cannot rename " + temp_.string() + " to " + final_.string() + ": " + ec.message());
  committed_ = true;
}

AtomicFile::AtomicFile(fs::path final_path, std::ios::openmode mode) : path_(std::move(final_path)) {
  errno = 0;
  stream_.open(path_.temp_path(), mode | std::ios::out | std::ios::trunc);
  // The final name first: the temporary one is an implementation detail.
  if (!stream_)
    throw Error("cannot write " + path_.final_path().string() + ": " + reason(errno) + " (while creating " +
                path_.temp_path().filename().string() + ")");
}

void AtomicFile::commit() {
  // errno is not reset by successful calls: it still holds the failed write's reason.
  if (stream_) stream_.flush();
  if (!stream_) throw Error("write failed for " + path_.final_path().string() + ": " + reason(errno));
  stream_.close();
  if (!stream_) throw Error("write failed for " + path_.final_path().string() + ": " + reason(errno));
  path_.commit();
}

void write_file_atomically(const fs::path& path, const std::string& contents) {
  AtomicFile f(path, std::ios::binary);
  f.stream() << contents;
  f.commit();
}

}  // namespace mspipe

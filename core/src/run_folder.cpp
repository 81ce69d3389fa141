#include "mspipe/runtime/run_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

#include "mspipe/error.hpp"

namespace mspipe {

namespace fs = std::filesystem;

namespace {

constexpr const char* kRecordHeader = "mspipe-run 1";

std::string utc_now() {
  std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// Only a plain name of one component is ever removed: a damaged or hand-edited
// record must not make a run delete anything outside its folder.
bool is_plain_entry_name(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos &&
         name.find('\0') == std::string::npos && name != RunFolder::kRecordName;
}

std::string read_all(int fd) {
  std::string text;
  char buf[4096];
  ::lseek(fd, 0, SEEK_SET);
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > (1u << 24)) break;  // a record is a few lines; never read a huge foreign file whole
  }
  return text;
}

void write_all(int fd, const std::string& text, const fs::path& record) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw DataError(record.string(), std::string("cannot write: ") + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
}

// "pid N, started T" from a record, for the message that refuses a second run.
std::string holder_of(const std::string& record_text) {
  std::istringstream in(record_text);
  std::string line, pid, started;
  while (std::getline(in, line)) {
    if (line.rfind("pid ", 0) == 0) pid = line.substr(4);
    if (line.rfind("started ", 0) == 0) started = line.substr(8);
  }
  if (pid.empty()) return "";
  return " (pid " + pid + (started.empty() ? "" : ", started " + started) + ")";
}

}  // namespace

bool is_partial_leftover_name(const std::string& name) {
  if (name.size() < 2 || name[0] != '.') return false;
  const auto at = name.find(".partial-", 1);
  return at != std::string::npos && at + 9 < name.size() && std::isdigit(static_cast<unsigned char>(name[at + 9]));
}

RunFolder::RunFolder(fs::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw DataError(dir_.string(), "cannot create the output folder: " + ec.message());
  const fs::path record = dir_ / kRecordName;
  fd_ = ::open(record.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw DataError(dir_.string(), std::string("cannot write into this output folder: cannot create ") + kRecordName +
                                       ": " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const std::string holder = err == EWOULDBLOCK ? holder_of(read_all(fd_)) : "";
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw DataError(dir_.string(), "the output folder is in use by another mspipe run" + holder +
                                         ": two runs never write into one folder; wait for it to end or give "
                                         "another --out");
    throw DataError(dir_.string(), std::string("cannot lock the output folder: ") + std::strerror(err));
  }
  try {
    const std::string previous = read_all(fd_);
    std::istringstream in(previous);
    std::string line;
    std::getline(in, line);
    if (line == kRecordHeader) {
      std::error_code exists_ec;
      while (std::getline(in, line)) {
        if (line.rfind("out ", 0) != 0) continue;
        const std::string name = line.substr(4);
        if (!is_plain_entry_name(name) || std::find(previous_.begin(), previous_.end(), name) != previous_.end())
          continue;
        if (fs::exists(fs::symlink_status(dir_ / name, exists_ec))) previous_.push_back(name);
      }
    }
    // Temporary leftovers of writers that were killed. No other run writes
    // here now (the lock), but a run folder nested inside this one has its own
    // record and its own runs: it is not walked.
    std::vector<fs::path> leftovers;
    for (auto it = fs::recursive_directory_iterator(dir_, fs::directory_options::skip_permission_denied, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      const std::string name = it->path().filename().string();
      std::error_code type_ec;
      const bool is_dir = it->is_directory(type_ec) && !it->is_symlink(type_ec);
      if (is_partial_leftover_name(name)) {
        leftovers.push_back(it->path());
        if (is_dir) it.disable_recursion_pending();
      } else if (is_dir && fs::exists(it->path() / kRecordName, type_ec)) {
        it.disable_recursion_pending();
      }
    }
    for (const auto& p : leftovers) {
      fs::remove_all(p, ec);
      if (ec) throw DataError(p.string(), "cannot remove this temporary leftover of a killed run: " + ec.message());
      removed_leftovers_.push_back(fs::relative(p, dir_).string());
    }
    // This run's pid at once (for the message refusing a second run); the
    // previous entries stay listed until they are removed.
    rewrite_record(previous_);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

void RunFolder::rewrite_record(const std::vector<std::string>& entries) {
  const fs::path record = dir_ / kRecordName;
  if (::ftruncate(fd_, 0) != 0) throw DataError(record.string(), std::string("cannot write: ") + std::strerror(errno));
  std::string text =
      std::string(kRecordHeader) + "\npid " + std::to_string(::getpid()) + "\nstarted " + utc_now() + "\n";
  for (const auto& name : entries) text += "out " + name + "\n";
  write_all(fd_, text, record);
}

std::string RunFolder::previous_output_holding(const fs::path& file) const {
  std::error_code ec;
  const fs::path target = fs::weakly_canonical(file, ec);
  if (ec) return "";
  for (const auto& name : previous_) {
    const fs::path entry = fs::weakly_canonical(dir_ / name, ec);
    if (ec) continue;
    // `target` is `entry` or below it.
    auto t = target.begin();
    bool inside = true;
    for (auto e = entry.begin(); e != entry.end(); ++e, ++t) {
      if (t == target.end() || *t != *e) {
        inside = false;
        break;
      }
    }
    if (inside) return name;
  }
  return "";
}

void RunFolder::replace_previous_outputs() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (started_) return;
  std::error_code ec;
  for (const auto& name : previous_) {
    const fs::path entry = dir_ / name;
    fs::remove_all(entry, ec);
    if (ec)
      throw DataError(entry.string(), "cannot remove this output of the previous run in the folder: " + ec.message());
    removed_outputs_.push_back(name);
  }
  rewrite_record(std::vector<std::string>(recorded_.begin(), recorded_.end()));
  started_ = true;
}

RunFolder::~RunFolder() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the flock
}

void RunFolder::record(const fs::path& relative) {
  const fs::path normal = relative.lexically_normal();
  if (normal.empty()) return;
  const std::string first = normal.begin()->string();
  if (!is_plain_entry_name(first)) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (!recorded_.insert(first).second || !started_) return;
  write_all(fd_, "out " + first + "\n", dir_ / kRecordName);
}

std::vector<std::string> RunFolder::foreign_entries() const {
  std::vector<std::string> names;
  std::error_code ec;
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = fs::directory_iterator(dir_, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.' || recorded_.count(name)) continue;
    names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace mspipe

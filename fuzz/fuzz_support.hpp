// Shared by the fuzz harnesses: a private scratch folder per process (the
// readers take paths, so the fuzzer's bytes are written to files first), and
// the split of one input into several files for the folder readers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <unistd.h>

// Both entry points are defined by every harness: libFuzzer calls them, and so
// does fuzz/replay_main.cpp in the ordinary build.
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace mspipe::fuzz {

namespace fs = std::filesystem;

/// This process's scratch folder (created on first use, removed at exit):
/// two fuzzers, or a fuzzer and a test, never share files.
inline const fs::path& scratch_dir() {
  // Never destroyed: a static path would be destroyed before the atexit
  // handler registered while it was built runs, which then read freed memory.
  static const fs::path* dir = [] {
    std::string templ = (fs::temp_directory_path() / "mspipe_fuzz_XXXXXX").string();
    if (!::mkdtemp(templ.data())) std::abort();
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(scratch_dir(), ec);
    });
    return new fs::path(templ);
  }();
  return *dir;
}

inline void write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) std::abort();  // the harness's own failure, not the reader's
}

/// An empty folder under the scratch folder, the same one for every input.
inline fs::path fresh_dir(const std::string& name) {
  const fs::path dir = scratch_dir() / name;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir;
}

/// Splits an input into files at each separator line "%%%": section i becomes
/// file i, and a file whose section is absent does not exist (a missing file
/// and an empty one are different cases for the readers). Seeds stay
/// readable text, and libFuzzer finds the separator in its dictionary of
/// compared bytes.
inline std::vector<std::string> sections(const std::uint8_t* data, std::size_t size, std::size_t max_sections) {
  static const std::string kSeparator = "\n%%%\n";
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (out.size() + 1 < max_sections) {
    const std::size_t at = text.find(kSeparator, begin);
    if (at == std::string::npos) break;
    out.push_back(text.substr(begin, at + 1 - begin));  // the file keeps its last newline
    begin = at + kSeparator.size();
  }
  out.push_back(text.substr(begin));
  return out;
}

/// FNV-1a 64, the checksum that ends a map file and a vocabulary. The binary
/// harnesses recompute it over the fuzzer's bytes: otherwise nearly every
/// mutation stops at "checksum mismatch" and the parser behind it is never
/// reached (that one comparison is tested by the readers' unit tests).
inline std::uint64_t fnv1a(const std::uint8_t* data, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= data[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

inline void put_u64(std::string& bytes, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) bytes[at + static_cast<std::size_t>(i)] = static_cast<char>(v >> (8 * i));
}

/// Sets the last 8 bytes to the checksum of the others (no-op when shorter).
inline void fix_checksum(std::string& bytes) {
  if (bytes.size() < 8) return;
  put_u64(bytes, bytes.size() - 8, fnv1a(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size() - 8));
}

/// MSPIPE_FUZZ_VERBOSE=1 prints each error the reader reported (to check that
/// a seed reaches what it was written for).
inline void report(const std::exception& e) {
  static const bool verbose = std::getenv("MSPIPE_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "reader error: %s\n", e.what());
}

}  // namespace mspipe::fuzz

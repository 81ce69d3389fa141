#include "calibration_files.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <cctype>
#include <fstream>

#include "mspipe/error.hpp"

namespace mspipe::calibration {
namespace fs = std::filesystem;

namespace {

bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff" ||
         ext == ".pgm" || ext == ".ppm";
}

}  // namespace

std::optional<long> view_number(const fs::path& file) {
  const std::string name = file.filename().string();
  std::size_t end = name.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(name[end - 1]))) --end;
  if (end == 0) return std::nullopt;
  std::size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(name[begin - 1]))) --begin;
  return std::stol(name.substr(begin, end - begin));
}

std::vector<fs::path> list_files(const fs::path& folder_or_glob) {
  std::vector<fs::path> files;
  const std::string name = folder_or_glob.filename().string();
  if (name.find_first_of("*?") != std::string::npos) {
    const fs::path folder = folder_or_glob.parent_path().empty() ? fs::path(".") : folder_or_glob.parent_path();
    if (!fs::is_directory(folder)) throw DataError(folder.string(), "no such folder");
    for (const auto& e : fs::directory_iterator(folder)) {
      if (e.is_regular_file() && fnmatch(name.c_str(), e.path().filename().c_str(), 0) == 0) files.push_back(e.path());
    }
  } else if (fs::is_directory(folder_or_glob)) {
    for (const auto& e : fs::directory_iterator(folder_or_glob)) {
      if (e.is_regular_file() && is_image(e.path())) files.push_back(e.path());
    }
  } else {
    throw DataError(folder_or_glob.string(), "no such folder (give a folder or a glob with * or ?)");
  }
  if (files.empty()) throw DataError(folder_or_glob.string(), "no file matches");
  const bool numbered = std::all_of(files.begin(), files.end(), [](const fs::path& p) { return view_number(p); });
  std::sort(files.begin(), files.end(), [numbered](const fs::path& a, const fs::path& b) {
    if (numbered && *view_number(a) != *view_number(b)) return *view_number(a) < *view_number(b);
    return a.filename() < b.filename();
  });
  return files;
}

Eigen::MatrixXd read_text_matrix(const fs::path& file, int rows, int cols) {
  std::ifstream in(file);
  if (!in) throw DataError(file.string(), "cannot open");
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (!(in >> m(r, c))) {
        throw DataError(file.string(), "expected " + std::to_string(rows * cols) + " numbers (" + std::to_string(rows) +
                                           "x" + std::to_string(cols) + "), found " + std::to_string(r * cols + c));
      }
    }
  }
  return m;
}

}  // namespace mspipe::calibration

#include "image_sequence.hpp"

#include <algorithm>
#include <cctype>

#include <opencv2/imgcodecs.hpp>

#include "mspipe/error.hpp"

namespace mspipe::sensors {

namespace fs = std::filesystem;

namespace {

bool wildcard_match(const char* pattern, const char* text) {
  if (*pattern == '\0') return *text == '\0';
  if (*pattern == '*') return wildcard_match(pattern + 1, text) || (*text && wildcard_match(pattern, text + 1));
  if (*text && (*pattern == '?' || *pattern == *text)) return wildcard_match(pattern + 1, text + 1);
  return false;
}

bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".pnm", ".webp"})
    if (ext == e) return true;
  return false;
}

// "frame2" < "frame10": digit runs compare by value.
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string x = a.substr(i, i2 - i), y = b.substr(j, j2 - j);
      x.erase(0, std::min(x.find_first_not_of('0'), x.size() - 1));
      y.erase(0, std::min(y.find_first_not_of('0'), y.size() - 1));
      if (x.size() != y.size()) return x.size() < y.size();
      if (x != y) return x < y;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

}  // namespace

std::vector<fs::path> list_images(const std::string& pattern) {
  fs::path p(pattern);
  fs::path folder = p;
  std::string name_pattern = "*";
  const bool glob = p.filename().string().find_first_of("*?") != std::string::npos;
  if (glob) {
    folder = p.parent_path().empty() ? fs::path(".") : p.parent_path();
    name_pattern = p.filename().string();
  }
  if (!glob && fs::is_regular_file(p)) {  // one image
    if (!is_image(p)) throw DataError(p.string(), "not an image file (by its extension)");
    return {p};
  }
  if (!fs::is_directory(folder)) throw DataError(folder.string(), "no such image folder or file");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.is_regular_file() && is_image(e.path()) && wildcard_match(name_pattern.c_str(), e.path().filename().c_str()))
      files.push_back(e.path());
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return natural_less(a.filename().string(), b.filename().string());
  });
  if (files.empty()) throw DataError(pattern, "no images found");
  return files;
}

ImageSequence::ImageSequence(const ImageSequenceOptions& options) : options_(options) {
  left_ = list_images(options.left);
  if (!options.right.empty()) {
    right_ = list_images(options.right);
    if (right_.size() != left_.size())
      throw DataError(options.right, std::to_string(right_.size()) + " right images for " +
                                         std::to_string(left_.size()) + " left images");
  }
  if (options.timestamps == "names")
    for (std::size_t i = 0; i < left_.size(); ++i) {
      const double t = timestamp(i);
      if (i > 0 && t <= timestamp(i - 1))
        throw DataError(left_[i].string(), "timestamps from file names must increase");
    }
}

double ImageSequence::timestamp(std::size_t index) const {
  if (options_.timestamps != "names") return static_cast<double>(index) / options_.rate_hz;
  const std::string stem = left_[index].stem().string();
  const auto b = stem.find_first_of("0123456789");
  if (b == std::string::npos)
    throw DataError(left_[index].string(), "no number in the file name to take a timestamp from");
  const auto e = stem.find_first_not_of("0123456789.", b);
  try {
    return std::stod(stem.substr(b, e == std::string::npos ? std::string::npos : e - b)) * options_.name_unit_s;
  } catch (const std::exception&) {
    throw DataError(left_[index].string(), "cannot read a timestamp from the file name");
  }
}

std::optional<Frame> ImageSequence::read(std::size_t index) {
  if (index >= left_.size()) return std::nullopt;
  Frame f;
  f.timestamp = timestamp(index);
  f.source = left_[index].string();
  f.image = cv::imread(left_[index].string(), cv::IMREAD_UNCHANGED);
  if (f.image.empty()) throw DataError(left_[index].string(), "cannot read image");
  f.camera = options_.camera;
  f.camera.width = f.image.cols;
  f.camera.height = f.image.rows;
  if (!right_.empty()) {
    f.right = cv::imread(right_[index].string(), cv::IMREAD_UNCHANGED);
    if (f.right.empty()) throw DataError(right_[index].string(), "cannot read image");
    if (f.right.size() != f.image.size()) throw DataError(right_[index].string(), "size differs from the left image");
    f.camera_right = options_.camera_right;
    f.camera_right.width = f.right.cols;
    f.camera_right.height = f.right.rows;
    f.T_left_right = options_.T_left_right;
  }
  return f;
}

}  // namespace mspipe::sensors

#include "tum_rgbd_dataset.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "mspipe/error.hpp"
#include "mspipe/io/text_lines.hpp"
#include "mspipe/io/tum.hpp"
#include "recording_metadata.hpp"

namespace mspipe::sensors {

namespace fs = std::filesystem;

std::vector<TimedFile> read_timed_list(const fs::path& list) {
  std::vector<TimedFile> out;
  for_each_data_line(list, [&](const std::string& line, int number) {
    std::istringstream ss(line);
    TimedFile f;
    std::string stamp, name;
    if (!(ss >> stamp >> name))
      throw DataError(list.string(), number, "expected 'timestamp filename', got '" + line + "'");
    // The whole first column is the number ("12abc" is not 12 followed by a file name).
    std::size_t used = 0;
    try {
      f.timestamp = std::stod(stamp, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != stamp.size() || !std::isfinite(f.timestamp))
      throw DataError(list.string(), number, "the timestamp '" + stamp + "' is not a number");
    f.file = list.parent_path() / name;
    f.line = number;
    out.push_back(std::move(f));
  });
  return out;
}

std::vector<std::pair<std::size_t, std::size_t>> associate_by_time(const std::vector<double>& a,
                                                                   const std::vector<double>& b,
                                                                   double max_difference) {
  struct Candidate {
    double diff;
    std::size_t i, j;
  };
  std::vector<Candidate> candidates;
  // Both lists sorted by time: a sliding window keeps this near-linear.
  std::size_t lo = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    while (lo < b.size() && b[lo] < a[i] - max_difference) ++lo;
    for (std::size_t j = lo; j < b.size() && b[j] <= a[i] + max_difference; ++j)
      candidates.push_back({std::abs(a[i] - b[j]), i, j});
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& x, const Candidate& y) { return x.diff < y.diff; });
  std::vector<bool> used_a(a.size()), used_b(b.size());
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const auto& c : candidates)
    if (!used_a[c.i] && !used_b[c.j]) {
      used_a[c.i] = used_b[c.j] = true;
      pairs.emplace_back(c.i, c.j);
    }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

namespace {

std::vector<double> times_of(const std::vector<TimedFile>& list) {
  std::vector<double> t;
  for (const auto& f : list) t.push_back(f.timestamp);
  return t;
}

// Throws DataError naming the first line whose timestamp goes back in time.
void check_increasing(const std::vector<TimedFile>& list, const fs::path& file) {
  for (std::size_t i = 1; i < list.size(); ++i) {
    if (list[i].timestamp < list[i - 1].timestamp) {
      throw DataError(file.string(), list[i].line,
                      "timestamps must not decrease: " + std::to_string(list[i].timestamp) + " follows " +
                          std::to_string(list[i - 1].timestamp) + " (line " + std::to_string(list[i - 1].line) + ")");
    }
  }
}

cv::Mat load(const fs::path& p, int flags) {
  cv::Mat m = cv::imread(p.string(), flags);
  if (m.empty()) throw DataError(p.string(), "cannot read image");
  return m;
}

}  // namespace

TumRgbdSequence::TumRgbdSequence(const fs::path& folder, const TumRgbdOptions& options)
    : folder_(folder), options_(options) {
  if (!fs::is_directory(folder)) throw DataError(folder.string(), "no such dataset folder");
  rgb_ = read_timed_list(folder / "rgb.txt");
  if (rgb_.empty()) throw DataError((folder / "rgb.txt").string(), "lists no frames");
  check_increasing(rgb_, folder / "rgb.txt");
  const std::vector<double> rgb_times = times_of(rgb_);

  std::vector<TimedFile> kept;
  std::vector<std::vector<fs::path>*> lists{&depth_, &right_, &labels_, &mask_};
  const char* names[] = {"depth.txt", "right.txt", "labels.txt", "mask.txt"};
  std::vector<std::vector<std::pair<std::size_t, std::size_t>>> pairs(4);
  std::vector<std::vector<TimedFile>> others(4);
  std::vector<bool> present(4, false);
  // A TUM RGB-D dataset without depth would run as RGB-only without a word: refuse it unless asked for.
  const bool recording = fs::exists(folder / "metadata.yaml");
  if (!fs::exists(folder / "depth.txt") &&
      (options.depth == TumDepth::kRequired || (options.depth == TumDepth::kAuto && !recording))) {
    throw DataError((folder / "depth.txt").string(),
                    "missing: a TUM RGB-D folder lists its depth images there (set depth: none to replay the colour "
                    "images alone)");
  }
  for (int k = 0; k < 4; ++k) {
    const fs::path list = folder / names[k];
    if (!fs::exists(list) || (k == 0 && options.depth == TumDepth::kNone)) continue;
    present[k] = true;
    others[k] = read_timed_list(list);
    check_increasing(others[k], list);
    pairs[k] = associate_by_time(rgb_times, times_of(others[k]), options.max_difference);
    if (pairs[k].empty())
      throw DataError(list.string(),
                      "no entry within " + std::to_string(options.max_difference) + " s of an rgb.txt timestamp");
  }
  // Keep the rgb frames that have a partner in every list present (depth is the one that matters).
  std::vector<std::vector<long>> partner(4, std::vector<long>(rgb_.size(), -1));
  for (int k = 0; k < 4; ++k)
    for (const auto& [i, j] : pairs[k]) partner[k][i] = static_cast<long>(j);
  for (std::size_t i = 0; i < rgb_.size(); ++i) {
    // Depth and right images make the frame; labels and masks may be missing on some frames.
    bool complete = true;
    for (int k = 0; k < 2; ++k)
      if (present[k] && partner[k][i] < 0) complete = false;
    if (!complete) continue;
    kept.push_back(rgb_[i]);
    for (int k = 0; k < 4; ++k)
      lists[k]->push_back(present[k] && partner[k][i] >= 0 ? others[k][static_cast<std::size_t>(partner[k][i])].file
                                                           : fs::path());
  }
  rgb_ = std::move(kept);

  const auto meta = read_recording_metadata(folder);
  if (meta) {  // a recording: its depth scale and stereo set-up always apply
    camera_ = meta->camera;
    camera_right_ = meta->camera_right;
    T_left_right_ = meta->T_left_right;
    options_.depth_scale = meta->depth_scale;
  }
  if (options.camera) {
    camera_ = *options.camera;  // given intrinsics override the left camera's
  } else if (!meta) {
    // TUM's published default intrinsics (ROS defaults) for its RGB-D sequences.
    camera_.fx = camera_.fy = 525.0;
    camera_.cx = 319.5;
    camera_.cy = 239.5;
    default_intrinsics_ = true;
  }
  if (fs::exists(folder / "groundtruth.txt")) groundtruth_ = read_tum_trajectory(folder / "groundtruth.txt");
}

std::optional<Frame> TumRgbdSequence::read(std::size_t index) {
  if (index >= rgb_.size()) return std::nullopt;
  Frame f;
  f.timestamp = rgb_[index].timestamp;
  f.source = rgb_[index].file.string();
  f.image = load(rgb_[index].file, cv::IMREAD_UNCHANGED);
  f.camera = camera_;
  f.camera.width = f.image.cols;
  f.camera.height = f.image.rows;
  if (!depth_[index].empty()) {
    cv::Mat raw = load(depth_[index], cv::IMREAD_UNCHANGED);
    if (raw.type() == CV_16UC1)
      raw.convertTo(f.depth, CV_32F, 1.0 / options_.depth_scale);
    else if (raw.type() == CV_32FC1)
      f.depth = raw;
    else
      throw DataError(depth_[index].string(), "depth must be a 16-bit (scaled) or 32-bit float single-channel image");
    if (f.depth.size() != f.image.size())
      throw DataError(depth_[index].string(), "depth size differs from the colour image's");
  }
  if (!right_[index].empty()) {
    f.right = load(right_[index], cv::IMREAD_UNCHANGED);
    f.camera_right = camera_right_;
    f.T_left_right = T_left_right_;
  }
  if (!labels_[index].empty()) f.labels = load(labels_[index], cv::IMREAD_UNCHANGED);
  if (!mask_[index].empty()) f.mask = load(mask_[index], cv::IMREAD_UNCHANGED);
  return f;
}

}  // namespace mspipe::sensors

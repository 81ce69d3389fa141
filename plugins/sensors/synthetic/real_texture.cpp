#include "real_texture.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

namespace mspipe::synthetic {
namespace fs = std::filesystem;
namespace {

// The official Endoscapes2023 test videos (the README of the data): refused even without matches.json.
const int kTestVideos[] = {165, 166, 169, 170, 176, 182, 183, 185, 188, 189};

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool is_image(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e == ".jpg" || e == ".jpeg" || e == ".png";
}

/// The mask of images/NAME.jpg: masks/NAME.png beside the images folder.
std::string mask_for(const fs::path& image) {
  const fs::path m = image.parent_path().parent_path() / "masks" / (image.stem().string() + ".png");
  std::error_code ec;
  return fs::is_regular_file(m, ec) ? m.string() : std::string();
}

fs::path find_auto_root() {
  std::error_code ec;
  if (const char* env = std::getenv("MSPIPE_DATA")) {
    for (const fs::path& p : {fs::path(env) / "surgical_images", fs::path(env)})
      if (fs::is_regular_file(p / "texture_candidates.txt", ec)) return p;
  }
  for (fs::path d = fs::current_path(ec); !d.empty(); d = d.parent_path()) {
    const fs::path p = d / "shared" / "data" / "surgical_images";
    if (fs::is_regular_file(p / "texture_candidates.txt", ec)) return p;
    if (d == d.parent_path()) break;
  }
  return {};
}

/// Valid texels: not a tool, not ignore, not a saturated highlight, not the black border.
cv::Mat valid_mask(const cv::Mat& image, const cv::Mat& labels) {
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  cv::Mat invalid = (grey > 235) | (grey < 25);
  if (!labels.empty() && labels.size() == image.size()) invalid |= (labels == 6) | (labels == 7) | (labels == 255);
  // Tool edges and their reflections on the tissue: a margin.
  cv::dilate(invalid, invalid, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(11, 11)));
  return invalid == 0;
}

}  // namespace

bool usable_for_texture(const std::string& stem, const std::string& matches) {
  const auto underscore = stem.find('_');
  if (underscore != std::string::npos) {
    const int video = std::atoi(stem.substr(0, underscore).c_str());
    for (int v : kTestVideos)
      if (v == video) return false;
  }
  if (matches.empty()) return true;
  // matches.json: "STEM": {"file_name": ..., "folders": ["semseg", "train"], ...}; no JSON library needed.
  const std::string key = "\"" + stem + "\"";
  const auto at = matches.find(key);
  if (at == std::string::npos) return false;  // unknown to the split: refuse
  const auto folders = matches.find("\"folders\"", at);
  if (folders == std::string::npos) return false;
  const auto close = matches.find(']', folders);
  const std::string list = matches.substr(folders, close - folders);
  return list.find("\"train\"") != std::string::npos;
}

TextureImages find_texture_images(const RealTextureOptions& options, std::uint64_t seed) {
  TextureImages out;
  std::error_code ec;
  std::vector<fs::path> candidates;
  fs::path base;
  if (options.source == "auto") {
    const fs::path root = find_auto_root();
    if (root.empty()) {
      out.problem =
          "no surgical_images/texture_candidates.txt in $MSPIPE_DATA or shared/data above the working directory";
      return out;
    }
    out.origin = (root / "texture_candidates.txt").string();
    base = root;
  } else {
    const fs::path src(options.source);
    if (fs::is_directory(src, ec)) {
      out.origin = src.string();
      for (const auto& e : fs::directory_iterator(src, ec))
        if (e.is_regular_file() && is_image(e.path())) candidates.push_back(e.path());
      std::sort(candidates.begin(), candidates.end());
    } else if (fs::is_regular_file(src, ec)) {
      out.origin = src.string();
      base = src.parent_path();
    } else {
      out.problem = "tissue_textures: " + options.source + " is neither a list file nor a folder";
      return out;
    }
  }
  if (!base.empty()) {
    std::ifstream in(out.origin);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string path;
      if (!(ls >> path) || path[0] == '#') continue;
      const fs::path p = fs::path(path).is_absolute() ? fs::path(path) : base / path;
      if (is_image(p) && fs::is_regular_file(p, ec)) candidates.push_back(p);
    }
  }
  // The split of each frame, from the matches.json of its dataset (images/ -> ../matches.json).
  std::vector<fs::path> usable;
  std::string cached_dir, matches;
  for (const fs::path& p : candidates) {
    const fs::path dataset = p.parent_path().parent_path();
    if (dataset.string() != cached_dir) {
      cached_dir = dataset.string();
      const fs::path mj = dataset / "matches.json";
      matches = fs::is_regular_file(mj, ec) ? read_text(mj) : std::string();
    }
    if (usable_for_texture(p.stem().string(), matches))
      usable.push_back(p);
    else
      ++out.refused_split;
  }
  std::mt19937_64 rng(seed * 0x2545F4914F6CDD1Dull + 3);
  std::shuffle(usable.begin(), usable.end(), rng);
  if (static_cast<int>(usable.size()) > options.max_images) usable.resize(static_cast<std::size_t>(options.max_images));
  std::sort(usable.begin(), usable.end());
  for (const fs::path& p : usable) {
    out.images.push_back(p.string());
    out.masks.push_back(mask_for(p));
  }
  if (out.images.empty() && out.problem.empty()) out.problem = "no usable (train split) image in " + out.origin;
  return out;
}

cv::Mat real_tissue_atlas(const TextureImages& set, cv::Size size, int patch_px, std::uint64_t seed) {
  struct Source {
    cv::Mat image, valid;
  };
  std::vector<Source> sources;
  for (std::size_t i = 0; i < set.images.size(); ++i) {
    Source s;
    s.image = cv::imread(set.images[i], cv::IMREAD_COLOR);
    if (s.image.empty() || s.image.cols < patch_px || s.image.rows < patch_px) continue;
    const cv::Mat labels = set.masks[i].empty() ? cv::Mat() : cv::imread(set.masks[i], cv::IMREAD_GRAYSCALE);
    s.valid = valid_mask(s.image, labels);
    sources.push_back(std::move(s));
  }
  if (sources.empty()) return {};

  const int p = patch_px, step = patch_px * 3 / 4;
  // A tent window: overlapping patches fade into each other.
  cv::Mat window(p, p, CV_32FC1);
  for (int y = 0; y < p; ++y)
    for (int x = 0; x < p; ++x) {
      const auto tent = [p](int i) { return 1.0f - std::abs((i + 0.5f) / (0.5f * p) - 1.0f) + 0.02f; };
      window.at<float>(y, x) = tent(x) * tent(y);
    }
  cv::Mat acc(size, CV_32FC3, cv::Scalar::all(0)), wsum(size, CV_32FC1, cv::Scalar(0));
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 101);
  const float target = 150.0f;  // mean grey after flattening; the organ tint and the renderer's light set the rest
  for (int y0 = -p / 4; y0 < size.height; y0 += step) {
    for (int x0 = -p / 4; x0 < size.width; x0 += step) {
      // The patch with the fewest invalid texels of a few random tries.
      const Source* best = nullptr;
      cv::Rect best_rect;
      double best_valid = -1;
      for (int attempt = 0; attempt < 12 && best_valid < 0.995; ++attempt) {
        const Source& s = sources[std::uniform_int_distribution<std::size_t>(0, sources.size() - 1)(rng)];
        const int x = std::uniform_int_distribution<int>(0, s.image.cols - p)(rng);
        const int y = std::uniform_int_distribution<int>(0, s.image.rows - p)(rng);
        const double v = cv::mean(s.valid(cv::Rect(x, y, p, p)))[0] / 255.0;
        if (v > best_valid) best_valid = v, best = &s, best_rect = cv::Rect(x, y, p, p);
      }
      cv::Mat patch, valid;
      best->image(best_rect).convertTo(patch, CV_32FC3);
      best->valid(best_rect).convertTo(valid, CV_32FC1, 1.0 / 255.0);
      // Fill invalid texels from their valid surroundings (normalised convolution), then flatten the lighting.
      cv::Mat wp, wv;
      std::vector<cv::Mat> ch;
      cv::split(patch, ch);
      cv::GaussianBlur(valid, wv, cv::Size(0, 0), 12);
      for (cv::Mat& c : ch) {
        cv::GaussianBlur(c.mul(valid), wp, cv::Size(0, 0), 12);
        c = c.mul(valid) + (wp / cv::max(wv, 1e-3)).mul(1.0f - valid);
      }
      cv::merge(ch, patch);
      cv::Mat grey, light;
      cv::cvtColor(patch, grey, cv::COLOR_BGR2GRAY);
      cv::GaussianBlur(grey, light, cv::Size(0, 0), p / 5.0);
      cv::Mat gain = target / cv::max(light, 8.0f);
      cv::split(patch, ch);
      for (cv::Mat& c : ch) c = c.mul(gain);
      cv::merge(ch, patch);
      // Accumulate the part inside the atlas.
      const cv::Rect dst = cv::Rect(x0, y0, p, p) & cv::Rect(0, 0, size.width, size.height);
      const cv::Rect src(dst.x - x0, dst.y - y0, dst.width, dst.height);
      cv::Mat w = window(src);
      cv::Mat w3;
      cv::merge(std::vector<cv::Mat>{w, w, w}, w3);
      cv::Mat acc_roi = acc(dst), wsum_roi = wsum(dst);
      acc_roi += patch(src).mul(w3);
      wsum_roi += w;
    }
  }
  cv::Mat w3;
  cv::merge(std::vector<cv::Mat>{wsum, wsum, wsum}, w3);
  cv::Mat atlas;
  cv::divide(acc, w3, acc);
  acc.convertTo(atlas, CV_8UC3);
  return atlas;
}

}  // namespace mspipe::synthetic

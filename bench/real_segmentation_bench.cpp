// Figures of docs/segmentation.md on real laparoscopic frames: instrument IoU,
// precision and recall per video and pooled, per-class anatomy IoU, and the
// time per 640x480 frame, for the network trained on real frames, the network
// trained on the synthetic scene only, and colour purity S' (thesis eq. 4.11)
// with its default threshold and with a threshold chosen on the training
// videos. Scored on the official Endoscapes2023 test videos (and, for
// reference, the validation videos the model was chosen on), and on the
// realistic synthetic scene (reporting seeds 101-104). Masks are read through
// the dataset's label mapping (models/datasets/).
//   mspipe_bench_real_segmentation SURGICAL_IMAGES_DIR [OUT_DIR]
// OUT_DIR: overlays of a few test frames (kept out of the repository: the
// frames' licence is non-commercial), and synthetic_beside_real.jpg (realistic
// synthetic frames above real training-video frames, thumbnails).
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "colour_purity.hpp"
#include "dataset_labels.hpp"
#include "label_table.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "segmentation_metrics.hpp"
#include "semantic_segmenter.hpp"
#include "synthetic_endoscope.hpp"

namespace fs = std::filesystem;
using namespace mspipe;
using namespace mspipe::segmentation;
using Clock = std::chrono::steady_clock;

namespace {

struct Sample {
  std::string name;
  int video = 0;
  cv::Mat image;   // BGR
  cv::Mat labels;  // mspipe ids, kIgnoreLabel where ignored
};

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::map<std::string, std::vector<Sample>> load_endoscapes(const fs::path& dir, const DatasetLabelMap& map) {
  const YAML::Node matches = YAML::LoadFile((dir / "matches.json").string());
  std::map<std::string, std::vector<Sample>> split;
  for (const auto& entry : matches) {
    Sample s;
    s.name = entry.first.as<std::string>();
    const std::string part = entry.second["folders"][1].as<std::string>();
    s.video = entry.second["annotations"][0]["video_id"].as<int>();
    const fs::path image = dir / "images" / (s.name + ".jpg"), mask = dir / "masks" / (s.name + ".png");
    s.image = cv::imread(image.string(), cv::IMREAD_COLOR);
    if (s.image.empty()) throw std::runtime_error("cannot read " + image.string());
    s.labels = map_dataset_labels(cv::imread(mask.string(), cv::IMREAD_UNCHANGED), map, mask.string());
    split[part].push_back(std::move(s));
  }
  for (auto& [part, samples] : split) {
    std::sort(samples.begin(), samples.end(), [](const Sample& a, const Sample& b) { return a.name < b.name; });
  }
  return split;
}

std::vector<Sample> load_cholecseg8k(const fs::path& folder, const std::string& image_glob_suffix,
                                     const std::string& mask_suffix, const DatasetLabelMap& map) {
  std::vector<Sample> out;
  for (const auto& e : fs::recursive_directory_iterator(folder)) {
    const std::string f = e.path().filename().string();
    if (f.size() <= image_glob_suffix.size() ||
        f.compare(f.size() - image_glob_suffix.size(), image_glob_suffix.size(), image_glob_suffix) != 0)
      continue;
    const std::string base = f.substr(0, f.size() - image_glob_suffix.size());
    fs::path mask = e.path().parent_path() / (base + mask_suffix);
    if (!fs::exists(mask)) mask = e.path().parent_path().parent_path() / "masks" / (base + mask_suffix);
    if (!fs::exists(mask)) continue;
    Sample s;
    s.name = base;
    s.image = cv::imread(e.path().string(), cv::IMREAD_COLOR);
    s.labels = map_dataset_labels(cv::imread(mask.string(), cv::IMREAD_UNCHANGED), map, mask.string());
    out.push_back(std::move(s));
  }
  std::sort(out.begin(), out.end(), [](const Sample& a, const Sample& b) { return a.name < b.name; });
  return out;
}

// The instrument mask's score, ignored pixels left out of both masks.
MaskScore score_instrument(const cv::Mat& predicted_mask, const cv::Mat& labels) {
  const int instrument = surgical_label_id("instrument");
  const cv::Mat valid = labels != kIgnoreLabel;
  cv::Mat truth = (labels == instrument), pred = predicted_mask != 0;
  truth &= valid;
  pred &= valid;
  return score_mask(pred, truth);
}

using Method = std::function<cv::Mat(const cv::Mat& bgr)>;  // instrument mask of a frame

struct Result {
  MaskScore pooled;
  std::map<int, MaskScore> per_video;
};

Result evaluate(const Method& method, const std::vector<Sample>& samples) {
  Result r;
  for (const Sample& s : samples) {
    const MaskScore m = score_instrument(method(s.image), s.labels);
    r.pooled += m;
    r.per_video[s.video] += m;
  }
  return r;
}

void print_methods(const std::string& title, const std::vector<std::pair<std::string, Method>>& methods,
                   const std::vector<Sample>& samples, bool per_video) {
  std::vector<Result> results;
  for (const auto& m : methods) results.push_back(evaluate(m.second, samples));
  std::printf(
      "\n## %s (%zu frames)\n| method | IoU (pooled) | precision | recall | mean IoU over videos |\n"
      "|---|---|---|---|---|\n",
      title.c_str(), samples.size());
  for (std::size_t i = 0; i < methods.size(); ++i) {
    double mean = 0;
    for (const auto& [v, s] : results[i].per_video) mean += s.iou();
    mean /= static_cast<double>(std::max<std::size_t>(results[i].per_video.size(), 1));
    std::printf("| %s | %.3f | %.3f | %.3f | %.3f |\n", methods[i].first.c_str(), results[i].pooled.iou(),
                results[i].pooled.precision(), results[i].pooled.recall(), mean);
  }
  if (!per_video || results.empty()) return;
  std::printf("\nInstrument IoU per video (precision / recall of the first method in brackets):\n| video | frames |");
  for (const auto& m : methods) std::printf(" %s |", m.first.c_str());
  std::printf("\n|---|---|");
  for (std::size_t i = 0; i < methods.size(); ++i) std::printf("---|");
  std::printf("\n");
  std::map<int, int> frames;
  for (const Sample& s : samples) ++frames[s.video];
  for (const auto& [video, n] : frames) {
    std::printf("| %d | %d |", video, n);
    for (std::size_t i = 0; i < methods.size(); ++i) {
      const MaskScore& s = results[i].per_video.at(video);
      if (i == 0)
        std::printf(" %.3f (%.2f / %.2f) |", s.iou(), s.precision(), s.recall());
      else
        std::printf(" %.3f |", s.iou());
    }
    std::printf("\n");
  }
}

void print_classes(SemanticSegmenter& net, const std::vector<Sample>& samples, const std::string& title) {
  ConfusionMatrix c(static_cast<int>(surgical_labels().size()));
  for (const Sample& s : samples) c.add(net.segment(s.image), s.labels);  // truth 255 (ignore) is skipped
  std::printf("\n## Per-class IoU, %s (%zu frames)\n| label | IoU | share of labelled pixels |\n|---|---|---|\n",
              title.c_str(), samples.size());
  std::int64_t total = 0;
  for (const LabelInfo& l : net.table()) total += c.truth_pixels(l.id);
  double sum = 0;
  int n = 0;
  for (const LabelInfo& l : net.table()) {
    if (c.truth_pixels(l.id) == 0) continue;
    std::printf("| %s | %.3f | %.3f |\n", l.name.c_str(), c.iou(l.id),
                static_cast<double>(c.truth_pixels(l.id)) / static_cast<double>(total));
    sum += c.iou(l.id);
    ++n;
  }
  std::printf("| **mean IoU** | **%.3f** | pixel accuracy %.3f |\n", n ? sum / n : 0.0, c.pixel_accuracy());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SURGICAL_IMAGES_DIR [OUT_DIR]\n", argv[0]);
    return 2;
  }
  const fs::path data = argv[1], out_dir = argc > 2 ? fs::path(argv[2]) : fs::path();
  const fs::path models = MSPIPE_SEGMENTATION_MODELS;
  cv::setNumThreads(2);
  const auto split =
      load_endoscapes(data / "endoscapes_seg50", read_dataset_label_map(models / "datasets/endoscapes2023.txt"));
  for (const char* part : {"train", "val", "test"}) {
    if (!split.count(part)) {
      std::fprintf(stderr, "%s: no %s frames\n", data.c_str(), part);
      return 1;
    }
  }

  SemanticModelOptions real_input;
  real_input.input_width = 320;
  real_input.input_height = 192;
  SemanticSegmenter real(models / "endoscapes_unet.onnx", read_model_label_table(models / "endoscapes_unet_labels.txt"),
                         real_input);
  SemanticSegmenter synthetic(models / "surgical_unet.onnx", read_model_label_table(models / "surgical_labels.txt"),
                              {});
  const std::vector<int> instrument_ids = {surgical_label_id("instrument"), surgical_label_id("saras_instrument")};
  auto network = [&](SemanticSegmenter& net) {
    return [&net, instrument_ids](const cv::Mat& bgr) { return labels_to_mask(net.segment(bgr), instrument_ids); };
  };
  auto purity = [](double max_purity) {
    InstrumentSegmentationOptions o;
    o.max_purity = max_purity;
    return [o](const cv::Mat& bgr) { return segment_instruments(bgr, o); };
  };

  // Colour purity's threshold chosen on the training videos only (pooled IoU).
  double best_threshold = 0.25, best_iou = -1;
  std::printf("## Colour purity S' threshold on the training videos (%zu frames)\n| max_purity | IoU |\n|---|---|\n",
              split.at("train").size());
  for (double t : {0.10, 0.15, 0.20, 0.25, 0.30, 0.35, 0.40, 0.50}) {
    const double iou = evaluate(purity(t), split.at("train")).pooled.iou();
    std::printf("| %.2f | %.3f |\n", t, iou);
    if (iou > best_iou) best_iou = iou, best_threshold = t;
  }
  char tuned[96];
  std::snprintf(tuned, sizeof tuned, "colour purity S', max_purity %.2f (chosen on train)", best_threshold);
  const std::vector<std::pair<std::string, Method>> methods = {
      {"network, real frames (endoscapes_unet)", network(real)},
      {"network, synthetic frames only (surgical_unet)", network(synthetic)},
      {"colour purity S', default max_purity 0.25", purity(0.25)},
      {tuned, purity(best_threshold)}};
  print_methods("Instrument segmentation, Endoscapes2023 test videos", methods, split.at("test"), true);
  print_methods("Instrument segmentation, Endoscapes2023 validation videos (the model was chosen on them)", methods,
                split.at("val"), false);
  print_classes(real, split.at("test"), "network on the Endoscapes2023 test videos");
  print_classes(real, split.at("val"), "network on the Endoscapes2023 validation videos");

  // CholecSeg8k: another annotation of the same hospital's surgeries (videos may overlap Endoscapes' training
  // videos), so not unseen data: shown for the annotation style and image size only.
  const auto binary = load_cholecseg8k(data / "cholecseg8k_video01_binary", "_frame.png", "_mask.png",
                                       read_dataset_label_map(models / "datasets/cholecseg8k_binary.txt"));
  const auto clip = load_cholecseg8k(data / "cholecseg8k_clip560_13class", "_endo.png", "_endo_watershed_mask.png",
                                     read_dataset_label_map(models / "datasets/cholecseg8k_13class.txt"));
  if (!binary.empty()) print_methods("CholecSeg8k video01, binary (same hospital: not unseen)", methods, binary, false);
  if (!clip.empty())
    print_methods("CholecSeg8k clip 560, 13 classes (same hospital: not unseen)", methods, clip, false);

  // The realistic synthetic scene (its default), reporting seeds, three instruments, 640x480 at 3 Hz.
  std::vector<Sample> synthetic_frames;
  std::vector<cv::Mat> synthetic_thumbs;
  for (std::uint64_t seed : {101, 102, 103, 104}) {
    synthetic::SyntheticEndoscopeOptions o;
    o.seed = seed;
    o.instruments = 3;
    o.rate_hz = 3.0;
    o.tof = false;
    o.gt_points = 0;
    const synthetic::SyntheticEndoscope scene(o);
    if (seed == 101) std::printf("\nsynthetic scene texture: %s\n", scene.texture_source().c_str());
    for (std::uint64_t k = 0; k < 20; ++k) {
      const synthetic::SyntheticSample f = scene.render(k);
      Sample s;
      s.video = static_cast<int>(seed);
      s.image = f.frame.image;
      // The generator's mask is the truth; its labels are Table 7.1 ids (instrument where the mask is).
      s.labels = cv::Mat(f.frame.mask.size(), CV_8UC1, cv::Scalar(0));
      s.labels.setTo(surgical_label_id("instrument"), f.frame.mask);
      synthetic_frames.push_back(s);
      if (k == 10) synthetic_thumbs.push_back(f.frame.image);
    }
  }
  print_methods("Instrument segmentation, realistic synthetic scene, seeds 101-104 (3 instruments)", methods,
                synthetic_frames, true);

  // Time per 640x480 frame (the test frames resized), median.
  std::vector<double> t_real, t_synthetic, t_purity;
  for (const Sample& s : split.at("test")) {
    cv::Mat f;
    cv::resize(s.image, f, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
    auto t0 = Clock::now();
    real.segment(f);
    t_real.push_back(ms_since(t0));
    t0 = Clock::now();
    synthetic.segment(f);
    t_synthetic.push_back(ms_since(t0));
    t0 = Clock::now();
    segment_instruments(f, InstrumentSegmentationOptions{});
    t_purity.push_back(ms_since(t0));
  }
  std::printf(
      "\n## Time per 640x480 frame (median over %zu frames, %d OpenCV threads)\n"
      "| method | ms |\n|---|---|\n| network, real frames (320x192 input, scores upsampled) | %.1f |\n"
      "| network, synthetic frames only (160x120 input) | %.1f |\n| colour purity S' | %.1f |\n",
      split.at("test").size(), cv::getNumThreads(), median(t_real), median(t_synthetic), median(t_purity));

  if (!out_dir.empty()) {
    fs::create_directories(out_dir);
    const auto& test = split.at("test");
    for (std::size_t i = 0; i < test.size(); i += std::max<std::size_t>(test.size() / 6, 1)) {
      cv::imwrite((out_dir / (test[i].name + "_network.jpg")).string(),
                  overlay_labels(test[i].image, real.segment(test[i].image), surgical_labels()));
    }
    // Realistic synthetic frames (top) beside real frames of training videos (bottom), 320 px wide each.
    std::vector<cv::Mat> top, bottom;
    const auto& train = split.at("train");
    for (std::size_t i = 0; i < 3 && i < synthetic_thumbs.size(); ++i) {
      cv::Mat t, r;
      cv::resize(synthetic_thumbs[i], t, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
      const cv::Mat& real_image = train[(i * 2 + 1) * train.size() / 7].image;
      const int crop_w = real_image.rows * 4 / 3;  // the same 4:3 view as the synthetic camera
      cv::resize(real_image(cv::Rect((real_image.cols - crop_w) / 2, 0, crop_w, real_image.rows)), r,
                 cv::Size(320, 240), 0, 0, cv::INTER_AREA);
      top.push_back(t);
      bottom.push_back(r);
    }
    cv::Mat a, b, figure;
    cv::hconcat(top, a);
    cv::hconcat(bottom, b);
    cv::vconcat(a, b, figure);
    cv::imwrite((out_dir / "synthetic_beside_real.jpg").string(), figure, {cv::IMWRITE_JPEG_QUALITY, 80});
    std::printf("\noverlays and synthetic_beside_real.jpg in %s\n", out_dir.c_str());
  }
  return 0;
}

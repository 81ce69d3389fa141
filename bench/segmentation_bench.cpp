// Figures of docs/segmentation.md: instrument IoU (colour purity, both
// measures, and the network) over a sequence with moving tools, per-class IoU
// of the semantic network on held-out seeds, template tracking errors, peg and
// ring pose errors, and the time per frame of each method.
//   mspipe_bench_segmentation [OUT_DIR [SECTIONS]]
// OUT_DIR: where the overlay images go; SECTIONS: a comma-separated subset of
// instruments,semantic,tracking,pegring (default: all).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "colour_purity.hpp"
#include "instrument_tracker.hpp"
#include "label_table.hpp"
#include "peg_ring.hpp"
#include "segmentation_metrics.hpp"
#include "semantic_segmenter.hpp"
#include "synthetic_endoscope.hpp"
#include "synthetic_sequences.hpp"
#include "template_tracker.hpp"

namespace fs = std::filesystem;
using namespace mspipe;
using namespace mspipe::segmentation;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::vector<Frame> render(std::uint64_t seed, int width, int height, int frames, double rate_hz, int instruments) {
  synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
  o.width = width;
  o.height = height;
  o.seed = seed;
  o.instruments = instruments;
  o.rate_hz = rate_hz;
  o.breathing.enabled = true;
  o.tof = false;
  o.gt_points = 0;
  const synthetic::SyntheticEndoscope scene(o);
  std::vector<Frame> out;
  for (int k = 0; k < frames; ++k) out.push_back(scene.render(static_cast<std::uint64_t>(k)).frame);
  return out;
}

void instruments(const fs::path& models, const fs::path& out_dir) {
  const std::vector<Frame> frames = render(5, 640, 480, 60, 10.0, 3);
  std::printf("\n## Instrument segmentation, 640x480, 60 frames (6 s, 3 moving tools, seed 5)\n");
  std::printf("| method | IoU (pooled) | mean per frame | min | precision | recall | ms/frame (median) |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  auto report = [](const char* name, const MaskScore& all, const std::vector<double>& ious,
                   const std::vector<double>& times) {
    double mean = 0;
    for (double v : ious) mean += v;
    std::printf("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.1f |\n", name, all.iou(), mean / ious.size(),
                *std::min_element(ious.begin(), ious.end()), all.precision(), all.recall(), median(times));
  };
  for (const auto& [name, measure, threshold] :
       {std::tuple<const char*, PurityMeasure, double>{"colour purity S' (eq. 4.11)", PurityMeasure::kModified, 0.25},
        {"HSI saturation S (eq. 4.10)", PurityMeasure::kStandard, 0.12}}) {
    InstrumentSegmentationOptions o;
    o.measure = measure;
    o.max_purity = threshold;
    MaskScore all;
    std::vector<double> ious, times;
    for (const Frame& f : frames) {
      const auto t0 = Clock::now();
      const cv::Mat m = segment_instruments(f.image, o);
      times.push_back(ms_since(t0));
      const MaskScore s = score_mask(m, f.mask);
      all += s;
      ious.push_back(s.iou());
    }
    report(name, all, ious, times);
    if (measure == PurityMeasure::kModified && !out_dir.empty()) {
      cv::Mat overlay = frames[30].image.clone();
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(segment_instruments(frames[30].image, o), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      cv::drawContours(overlay, contours, -1, cv::Scalar(0, 255, 0), 2);
      cv::imwrite((out_dir / "instruments_colour.png").string(), overlay);
    }
  }
  SemanticSegmenter net(models / "surgical_unet.onnx", read_label_table(models / "surgical_labels.txt"), {});
  MaskScore all;
  std::vector<double> ious, times;
  for (const Frame& f : frames) {
    const auto t0 = Clock::now();
    const cv::Mat m = labels_to_mask(net.segment(f.image), {1, 2});
    times.push_back(ms_since(t0));
    const MaskScore s = score_mask(m, f.mask);
    all += s;
    ious.push_back(s.iou());
  }
  report("semantic network (instrument labels)", all, ious, times);
}

void semantic(const fs::path& models, const fs::path& out_dir) {
  const std::vector<LabelInfo> table = read_label_table(models / "surgical_labels.txt");
  SemanticSegmenter net(models / "surgical_unet.onnx", table, {});
  ConfusionMatrix c(static_cast<int>(table.size()));
  std::vector<double> times_small, times_full;
  int n = 0;
  for (std::uint64_t seed : {31, 32, 33, 34}) {
    for (const Frame& f : render(seed, 160, 120, 40, 3.0, 3)) {
      const auto t0 = Clock::now();
      const cv::Mat l = net.segment(f.image);
      times_small.push_back(ms_since(t0));
      c.add(l, f.labels);
      ++n;
    }
  }
  std::printf("\n## Semantic network on held-out seeds 31-34 (%d frames, 160x120, 3 tools, breathing)\n", n);
  std::printf("| label | IoU | share of pixels |\n|---|---|---|\n");
  std::int64_t total = 0;
  for (const LabelInfo& l : table) total += c.truth_pixels(l.id);
  for (const LabelInfo& l : table) {
    if (c.truth_pixels(l.id) == 0) continue;
    std::printf("| %s | %.3f | %.3f |\n", l.name.c_str(), c.iou(l.id),
                static_cast<double>(c.truth_pixels(l.id)) / static_cast<double>(total));
  }
  std::printf("| **mean IoU** | **%.3f** | pixel accuracy %.3f |\n", c.mean_iou(), c.pixel_accuracy());
  const std::vector<Frame> full = render(33, 640, 480, 12, 3.0, 3);
  ConfusionMatrix cf(static_cast<int>(table.size()));
  for (const Frame& f : full) {
    const auto t0 = Clock::now();
    const cv::Mat l = net.segment(f.image);
    times_full.push_back(ms_since(t0));
    cf.add(l, f.labels);
  }
  std::printf(
      "time per frame (median): %.1f ms at 160x120, %.1f ms at 640x480 (resize + upsampled scores); "
      "640x480 mIoU %.3f\n",
      median(times_small), median(times_full), cf.mean_iou());
  if (!out_dir.empty()) {
    const Frame& f = full[6];
    const cv::Mat l = net.segment(f.image);
    cv::imwrite((out_dir / "semantic_overlay.png").string(), overlay_labels(f.image, l, table));
    cv::imwrite((out_dir / "semantic_truth.png").string(), overlay_labels(f.image, f.labels, table));
  }
}

void tracking() {
  std::printf("\n## Template tracking, moving textured patch (64 px) over 640x480 synthetic frames, 120 frames\n");
  std::printf(
      "| method | tracked / whole in view | mean px | max px | mean 3-D mm | recovered after (frames) | "
      "false tracks | ms/frame tracking | ms/frame searching |\n|---|---|---|---|---|---|---|---|---|\n");
  const testing::PatchSequence s = testing::moving_patch_sequence(120, 640, 480, 64, 3, 2);
  for (int method : {cv::TM_CCORR_NORMED, cv::TM_CCOEFF_NORMED}) {
    TemplateTrackerOptions o;
    o.match_method = method;
    if (method == cv::TM_CCOEFF_NORMED) {
      o.match_threshold = 0.8;
      o.keep_threshold = 0.6;
    }
    TemplateTracker tracker(s.patch, o);
    double sum_px = 0, max_px = 0, sum_mm = 0;
    int n = 0, n3 = 0, in_view = 0, false_tracks = 0, recovered = -1, reentered = -1;
    bool left = false;
    std::vector<double> t_track, t_search;
    for (std::size_t k = 0; k < s.frames.size(); ++k) {
      const Frame& f = s.frames[k];
      const bool was_tracked = tracker.last().tracked;
      const auto t0 = Clock::now();
      const TemplateTrack t = tracker.update(f.image, f.depth, f.camera, f.timestamp);
      (was_tracked && t.tracked && !t.detected ? t_track : t_search).push_back(ms_since(t0));
      if (!s.partly_in_view[k]) left = true;
      if (left && s.whole_in_view[k] && reentered < 0) reentered = static_cast<int>(k);
      if (reentered >= 0 && recovered < 0 && t.tracked) recovered = static_cast<int>(k) - reentered;
      if (!s.partly_in_view[k]) false_tracks += t.tracked;
      if (!s.whole_in_view[k]) continue;
      ++in_view;
      if (!t.tracked) continue;
      const double e = cv::norm(t.centre - s.centres[k]);
      sum_px += e;
      max_px = std::max(max_px, e);
      ++n;
      if (t.has_position) {
        sum_mm += 1000.0 * (t.position - s.positions[k]).norm();
        ++n3;
      }
    }
    std::printf("| %s | %d / %d | %.3f | %.3f | %.3f | %d | %d | %.2f | %.2f |\n",
                method == cv::TM_CCORR_NORMED ? "TM_CCORR_NORMED (eq. 4.1)" : "TM_CCOEFF_NORMED", n, in_view,
                sum_px / std::max(1, n), max_px, sum_mm / std::max(1, n3), recovered, false_tracks, median(t_track),
                median(t_search));
  }
  InstrumentTracker it({});
  std::vector<double> times;
  const std::vector<Frame> frames = render(8, 640, 480, 30, 30.0, 2);
  for (const Frame& f : frames) {
    const auto t0 = Clock::now();
    it.update(f.image, f.mask, f.depth, f.camera);
    times.push_back(ms_since(t0));
  }
  std::printf("instrument feature tracking (200 features, cloud every 2nd pixel), 640x480: %.1f ms/frame (median)\n",
              median(times));
}

void peg_ring() {
  std::printf("\n## Peg and ring, synthetic board (4 pegs, 4 rings), 10 seeds per noise level\n");
  std::printf(
      "| depth noise | found | ring centre mm (mean / max) | ring axis deg (mean / max) | peg centre mm "
      "(mean / max) | peg axis deg (mean / max) | points | ms (rings+pegs) | ms (rings only) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (double noise : {0.0002, 0.0005, 0.001}) {
    double rc = 0, rcm = 0, ra = 0, ram = 0, pc = 0, pcm = 0, pa = 0, pam = 0;
    int rings = 0, pegs = 0, expected = 0;
    std::size_t points = 0;
    std::vector<double> t_all, t_rings;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const testing::PegBoard b = testing::peg_board(seed, noise);
      points += b.cloud.size();
      auto t0 = Clock::now();
      const auto found = detect_pegs_rings(b.cloud, {}, true, true);
      t_all.push_back(ms_since(t0));
      t0 = Clock::now();
      detect_pegs_rings(b.cloud, {}, true, false);
      t_rings.push_back(ms_since(t0));
      for (const auto& truth : b.objects) {
        ++expected;
        for (const auto& o : found) {
          if (o.colour != truth.colour || (o.kind == PegRingObject::Kind::kRing) != truth.ring) continue;
          const double c = 1000.0 * (o.centre - truth.centre).norm(), a = axis_angle_deg(o.axis, truth.axis);
          if (truth.ring) {
            rc += c, rcm = std::max(rcm, c), ra += a, ram = std::max(ram, a), ++rings;
          } else {
            pc += c, pcm = std::max(pcm, c), pa += a, pam = std::max(pam, a), ++pegs;
          }
        }
      }
    }
    std::printf("| %.1f mm | %d / %d | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %zu | %.0f | %.0f |\n",
                noise * 1000, rings + pegs, expected, rc / rings, rcm, ra / rings, ram, pc / pegs, pcm, pa / pegs, pam,
                points / 10, median(t_all), median(t_rings));
  }
}

}  // namespace

int main(int argc, char** argv) {
  const fs::path models = MSPIPE_SEGMENTATION_MODELS;
  const fs::path out_dir = argc > 1 ? fs::path(argv[1]) : fs::path();
  if (!out_dir.empty()) fs::create_directories(out_dir);
  std::printf("# mspipe_bench_segmentation (cv::getNumThreads() = %d)\n", cv::getNumThreads());
  const std::string sections = argc > 2 ? argv[2] : "instruments,semantic,tracking,pegring";
  auto wanted = [&](const char* name) { return sections.find(name) != std::string::npos; };
  if (wanted("instruments")) instruments(models, out_dir);
  if (wanted("semantic")) semantic(models, out_dir);
  if (wanted("tracking")) tracking();
  if (wanted("pegring")) peg_ring();
  return 0;
}

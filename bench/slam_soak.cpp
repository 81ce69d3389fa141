// Soak of slam.orb's SLAM (issue 24): many frames of a path that goes over the
// same place again and again, reporting memory (VmRSS), tracking time per
// frame and the map's size as the run goes on. A map that grows with every lap
// over places it already covers is the failure this looks for.
//
// The path: the synthetic endoscope's first `half` frames forwards, then
// backwards, and again (a lap is 2 x (half - 1) frames, with no frame shown
// twice in a row), so each lap revisits exactly the views of the first one.
// Timestamps keep increasing (frame k at k / 30 s). Rigid ideal scene, no
// instruments, as the canned SLAM pipelines; relocalisation and loop closing
// on, as in slam.orb.
//
//   mspipe_bench_slam_soak OUT_DIR [--frames 10000] [--half 300] [--every 500]
//                          [--mode monocular|rgbd] [--inline]
// monocular uses the robot's kinematics for scale; --inline maps on the
// calling thread (slam.orb's parallel: false), else in the mapping and
// loop-closing threads (parallel: true, slam.orb's default).
// Writes OUT_DIR/soak.csv (one row per window) and OUT_DIR/soak.png.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mspipe/statistics.hpp"
#include "place_recognition/loop_closer.hpp"
#include "place_recognition/relocalizer.hpp"
#include "slam_test_support.hpp"

namespace {

using mspipe::percentile;
using mspipe::slam::SensorMode;

double rss_mb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;  // kB
  return 0.0;
}

struct Row {
  int frame = 0;  ///< frames processed so far
  double lap = 0, rss_mb = 0, ms_median = 0, ms_p95 = 0;
  std::size_t keyframes = 0, points = 0;
  std::uint64_t keyframes_created = 0, keyframes_culled = 0, points_created = 0, points_culled = 0;
  int lost = 0;  ///< frames without a pose in the window
};

/// Four stacked panels against the frame index: RSS, ms/frame (median, p95), keyframes, map points.
void plot(const std::vector<Row>& rows, const std::string& title, const std::string& file) {
  const int W = 900, H = 220, left = 80, right = 20, top = 28, bottom = 30, panels = 4;
  cv::Mat img(H * panels, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const double fmax = rows.empty() ? 1.0 : rows.back().frame;
  struct Series {
    const char* name;
    std::vector<std::vector<double>> lines;  // one or two curves
  };
  std::vector<Series> series(panels);
  series[0].name = "RSS (MB)";
  series[1].name = "ms per frame in process() (median, p95)";
  series[2].name = "keyframes";
  series[3].name = "map points";
  series[0].lines.resize(1);
  series[1].lines.resize(2);
  series[2].lines.resize(1);
  series[3].lines.resize(1);
  for (const Row& r : rows) {
    series[0].lines[0].push_back(r.rss_mb);
    series[1].lines[0].push_back(r.ms_median);
    series[1].lines[1].push_back(r.ms_p95);
    series[2].lines[0].push_back(static_cast<double>(r.keyframes));
    series[3].lines[0].push_back(static_cast<double>(r.points));
  }
  const cv::Scalar colours[2] = {cv::Scalar(180, 80, 0), cv::Scalar(0, 100, 220)};
  for (int p = 0; p < panels; ++p) {
    const int y0 = p * H;
    double vmax = 0;
    for (const auto& l : series[p].lines)
      for (double v : l) vmax = std::max(vmax, v);
    vmax = vmax > 0 ? vmax * 1.1 : 1.0;
    const cv::Rect area(left, y0 + top, W - left - right, H - top - bottom);
    cv::rectangle(img, area, cv::Scalar(0, 0, 0));
    cv::putText(img, series[p].name, {left, y0 + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    char label[32];
    std::snprintf(label, sizeof label, "%.0f", vmax);
    if (vmax < 100) std::snprintf(label, sizeof label, "%.1f", vmax);
    cv::putText(img, label, {5, area.y + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::putText(img, "0", {5, area.y + area.height}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    auto to_px = [&](double f, double v) {
      return cv::Point(area.x + static_cast<int>(f / fmax * area.width),
                       area.y + area.height - static_cast<int>(v / vmax * area.height));
    };
    for (std::size_t c = 0; c < series[p].lines.size(); ++c)
      for (std::size_t i = 1; i < rows.size(); ++i)
        cv::line(img, to_px(rows[i - 1].frame, series[p].lines[c][i - 1]), to_px(rows[i].frame, series[p].lines[c][i]),
                 colours[c], 2, cv::LINE_AA);
    if (p == panels - 1) {
      std::snprintf(label, sizeof label, "frame %.0f", fmax);
      cv::putText(img, label, {W - right - 110, y0 + H - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                  cv::LINE_AA);
    }
  }
  cv::putText(img, title, {W / 2 - 60, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(80, 80, 80), 1, cv::LINE_AA);
  cv::imwrite(file, img);
}

int usage() {
  std::fprintf(stderr,
               "usage: mspipe_bench_slam_soak OUT_DIR [--frames N] [--half N] [--every N] [--mode monocular|rgbd] "
               "[--inline]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  namespace t = mspipe::slam::testing;
  if (argc < 2 || argv[1][0] == '-') return usage();
  const std::filesystem::path out = argv[1];
  int frames = 10000, half = 300, every = 500;
  SensorMode mode = SensorMode::kMonocular;
  bool inline_mapping = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--frames" && has_value) {
      frames = std::atoi(argv[++i]);
    } else if (a == "--half" && has_value) {
      half = std::atoi(argv[++i]);
    } else if (a == "--every" && has_value) {
      every = std::atoi(argv[++i]);
    } else if (a == "--mode" && has_value) {
      const std::string m = argv[++i];
      if (m == "monocular") {
        mode = SensorMode::kMonocular;
      } else if (m == "rgbd") {
        mode = SensorMode::kRgbd;
      } else {
        return usage();
      }
    } else if (a == "--inline") {
      inline_mapping = true;
    } else {
      return usage();
    }
  }
  if (frames < 1 || half < 3 || every < 1) return usage();
  if (!t::committed_vocabulary()) {
    std::fprintf(stderr, "the committed vocabulary plugins/slam/vocabulary/orb_k10_l4.msvoc is missing\n");
    return 1;
  }
  std::filesystem::create_directories(out);

  const mspipe::synthetic::SyntheticEndoscope scene(t::static_scene_options(false));
  mspipe::slam::SlamOptions o;
  o.mode = mode;
  o.mapping_thread = !inline_mapping;
  mspipe::slam::SlamSystem slam(o, t::committed_vocabulary());  // relocalization and loop closing on, as slam.orb

  const int P = half - 1;  // a lap: scene frames 0..P..1
  const int lap = 2 * P;
  std::printf("# slam soak: %s, %s mapping, %d frames, lap %d frames (scene frames 0-%d and back)\n",
              mode == SensorMode::kRgbd ? "rgbd" : "monocular+kinematics", inline_mapping ? "inline" : "threaded",
              frames, lap, P);
  std::printf("%7s %6s %8s %8s %8s %6s %7s %8s %7s %6s\n", "frame", "lap", "rss_MB", "ms_med", "ms_p95", "kfs",
              "points", "kf_made", "kf_cull", "lost");
  std::vector<Row> rows;
  std::vector<double> window;
  int lost = 0;
  const double rss0 = rss_mb();
  for (int k = 0; k < frames; ++k) {
    mspipe::synthetic::SyntheticSample sample =
        scene.render(t::revisiting_path_frame(static_cast<std::uint64_t>(k), static_cast<std::uint64_t>(half)));
    sample.frame.timestamp = k / 30.0;
    sample.kinematics.timestamp = sample.frame.timestamp;
    if (mode != SensorMode::kRgbd) sample.frame.depth = cv::Mat();
    const mspipe::slam::FrameResult r =
        slam.process(sample.frame, mode == SensorMode::kMonocular ? &sample.kinematics : nullptr);
    window.push_back(r.time_ms + r.mapping_ms);
    if (!r.valid) ++lost;
    if ((k + 1) % every == 0 || k + 1 == frames) {
      Row row;
      row.frame = k + 1;
      row.lap = static_cast<double>(k + 1) / lap;
      row.rss_mb = rss_mb();
      row.ms_median = percentile(window, 0.5);
      row.ms_p95 = percentile(window, 0.95);
      row.keyframes = slam.num_keyframes();
      row.points = slam.num_points();
      const mspipe::slam::LocalMappingStats st = slam.mapping_stats();
      row.keyframes_created = st.keyframes;
      row.keyframes_culled = st.keyframes_culled;
      row.points_created = st.points_created;
      row.points_culled = st.points_culled;
      row.lost = lost;
      rows.push_back(row);
      std::printf("%7d %6.2f %8.1f %8.2f %8.2f %6zu %7zu %8llu %7llu %6d\n", row.frame, row.lap, row.rss_mb,
                  row.ms_median, row.ms_p95, row.keyframes, row.points,
                  static_cast<unsigned long long>(row.keyframes_created),
                  static_cast<unsigned long long>(row.keyframes_culled), row.lost);
      std::fflush(stdout);
      window.clear();
      lost = 0;
    }
  }
  slam.finish();
  const mspipe::slam::LoopClosingStats ls = slam.loop_closer()->stats();
  std::printf("# end: keyframes %zu, points %zu, loops closed %llu, RSS %.1f MB (%.1f MB at start)\n",
              slam.num_keyframes(), slam.num_points(), static_cast<unsigned long long>(ls.loops.size()), rss_mb(),
              rss0);

  std::ofstream csv(out / "soak.csv");
  csv << "frame,lap,rss_mb,ms_median,ms_p95,keyframes,map_points,keyframes_created,keyframes_culled,points_created,"
         "points_culled,lost_frames\n";
  for (const Row& r : rows)
    csv << r.frame << ',' << r.lap << ',' << r.rss_mb << ',' << r.ms_median << ',' << r.ms_p95 << ',' << r.keyframes
        << ',' << r.points << ',' << r.keyframes_created << ',' << r.keyframes_culled << ',' << r.points_created << ','
        << r.points_culled << ',' << r.lost << '\n';
  plot(rows,
       std::string("slam soak, ") + (mode == SensorMode::kRgbd ? "rgbd" : "monocular+kinematics") +
           (inline_mapping ? ", inline" : ", threaded"),
       (out / "soak.png").string());
  std::printf("# wrote %s and %s\n", (out / "soak.csv").c_str(), (out / "soak.png").c_str());
  return 0;
}

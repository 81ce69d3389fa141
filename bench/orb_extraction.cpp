// ORB extraction and vocabulary timings of the SLAM's feature library:
// median and p95 time to extract 1000 features at 640x480 from synthetic
// frames and real images, with OpenCV's cv::ORB at the same count beside it
// (ORB-SLAM2 reports 11.5 ms), and the committed vocabulary's load and
// transform times.
//
//   mspipe_bench_orb [repetitions per image, default 20] [OpenCV threads, default OpenCV's]
//
// Wall-clock median and p95, and the median process CPU time (all threads),
// which stays meaningful when other work shares the machine.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "features/bow_vocabulary.hpp"
#include "features/orb_extractor.hpp"
#include "synthetic_endoscope.hpp"

namespace {

using mspipe::slam::BowVector;
using mspipe::slam::BowVocabulary;
using mspipe::slam::FeatureVector;
using mspipe::slam::OrbExtractor;
using mspipe::slam::OrbExtractorOptions;
using mspipe::slam::OrbFeatures;

struct Stats {
  double median = 0, p95 = 0, mean_count = 0;
  double cpu_median = 0;  ///< process CPU time (all threads): the work, whatever else runs on the machine
};

double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

double elapsed_ms(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

Stats summarise(std::vector<double> times, double count_sum, const std::vector<double>& cpu = {}) {
  Stats s;
  if (times.empty()) return s;
  s.cpu_median = median_of(cpu);
  s.mean_count = count_sum / static_cast<double>(times.size());
  std::sort(times.begin(), times.end());
  s.median = times[times.size() / 2];
  s.p95 = times[std::min(times.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(times.size())))];
  return s;
}

// Times `extract` over every image `repetitions` times, interleaved so that
// a slow spell of the machine spreads over all images.
Stats time_extraction(const std::vector<cv::Mat>& images, int repetitions,
                      const std::function<std::size_t(const cv::Mat&)>& extract) {
  for (const cv::Mat& img : images) extract(img);  // warm-up: allocations, OpenCV's dispatch
  std::vector<double> times, cpu;
  double count = 0;
  for (int r = 0; r < repetitions; ++r) {
    for (const cv::Mat& img : images) {
      const double cpu_start = cpu_ms();
      const auto start = std::chrono::steady_clock::now();
      const std::size_t n = extract(img);
      times.push_back(elapsed_ms(start));
      cpu.push_back(cpu_ms() - cpu_start);
      count += static_cast<double>(n);
    }
  }
  return summarise(times, count, cpu);
}

void print(const char* what, const Stats& s) {
  std::printf("%-46s median %6.2f ms  p95 %6.2f ms  cpu %6.2f ms  features %5.0f\n", what, s.median, s.p95,
              s.cpu_median, s.mean_count);
}

}  // namespace

int main(int argc, char** argv) {
  const int repetitions = argc > 1 ? std::max(1, std::atoi(argv[1])) : 20;
  if (argc > 2) cv::setNumThreads(std::atoi(argv[2]));
  std::printf("OpenCV %s, %d threads; %d repetitions per image\n", CV_VERSION, cv::getNumThreads(), repetitions);

  std::vector<cv::Mat> synthetic, real;
  {
    mspipe::synthetic::SyntheticEndoscopeOptions o = mspipe::synthetic::SyntheticEndoscopeOptions::ideal();
    o.tof = false;
    const mspipe::synthetic::SyntheticEndoscope scene(o);
    for (std::uint64_t k = 0; k < 300; k += 30) {
      cv::Mat grey;
      cv::cvtColor(scene.render(k).frame.image, grey, cv::COLOR_BGR2GRAY);
      synthetic.push_back(grey);
    }
  }
  const std::string data = MSPIPE_SHARED_DATA;
  for (int i = 1; i <= 5; ++i) {
    const cv::Mat img =
        cv::imread(data + "/slambook/rgbd_5frames/color/" + std::to_string(i) + ".png", cv::IMREAD_GRAYSCALE);
    if (!img.empty()) real.push_back(img);
  }

  const OrbExtractor ours{OrbExtractorOptions{}};
  OrbExtractorOptions parallel_options;
  parallel_options.parallel = true;
  const OrbExtractor parallel{parallel_options};
  const cv::Ptr<cv::ORB> opencv = cv::ORB::create(1000);
  auto run_ours = [&](const cv::Mat& img) { return ours.extract(img).keypoints.size(); };
  auto run_parallel = [&](const cv::Mat& img) { return parallel.extract(img).keypoints.size(); };
  auto run_opencv = [&](const cv::Mat& img) {
    std::vector<cv::KeyPoint> keys;
    cv::Mat descriptors;
    opencv->detectAndCompute(img, cv::noArray(), keys, descriptors);
    return keys.size();
  };

  std::printf("\nORB extraction, 640x480, 1000 features (8 levels, factor 1.2)\n");
  print("mspipe OrbExtractor, synthetic (10 frames)", time_extraction(synthetic, repetitions, run_ours));
  print("  levels in parallel (OpenCV's pool)", time_extraction(synthetic, repetitions, run_parallel));
  print("cv::ORB 1000, synthetic (10 frames)", time_extraction(synthetic, repetitions, run_opencv));
  if (real.empty()) {
    std::printf("(real images skipped: %s/slambook/rgbd_5frames missing)\n", data.c_str());
  } else {
    print("mspipe OrbExtractor, real (slambook 5 frames)", time_extraction(real, repetitions, run_ours));
    print("  levels in parallel (OpenCV's pool)", time_extraction(real, repetitions, run_parallel));
    print("cv::ORB 1000, real (slambook 5 frames)", time_extraction(real, repetitions, run_opencv));
    // With a mask over a third of the image (the distribution runs twice to count the rejections).
    cv::Mat mask(real.front().size(), CV_8UC1, cv::Scalar(0));
    mask(cv::Rect(0, 0, mask.cols / 3, mask.rows)).setTo(255);
    print("mspipe OrbExtractor, real, 1/3 masked", time_extraction(real, repetitions, [&](const cv::Mat& img) {
            return ours.extract(img, mask).keypoints.size();
          }));
  }
  std::printf("reference: ORB-SLAM2 paper, 11.5 ms at 640x480 / 1000 features\n");

  const std::string vocabulary_file = std::string(MSPIPE_SOURCE_DIR) + "/plugins/slam/vocabulary/orb_k10_l4.msvoc";
  if (!std::filesystem::exists(vocabulary_file)) {
    std::printf("\n(vocabulary timings skipped: %s missing)\n", vocabulary_file.c_str());
    return 0;
  }
  std::vector<double> load_times;
  BowVocabulary vocabulary;
  for (int r = 0; r < std::max(5, repetitions); ++r) {
    const auto start = std::chrono::steady_clock::now();
    vocabulary = BowVocabulary::load(vocabulary_file);
    load_times.push_back(elapsed_ms(start));
  }
  const Stats load = summarise(load_times, 0);
  std::printf("\nVocabulary %s: %zu words, %zu nodes, %ju bytes\n",
              std::filesystem::path(vocabulary_file).filename().c_str(), vocabulary.size(), vocabulary.num_nodes(),
              static_cast<std::uintmax_t>(std::filesystem::file_size(vocabulary_file)));
  std::printf("%-46s median %6.2f ms  p95 %6.2f ms\n", "load", load.median, load.p95);

  std::vector<cv::Mat> descriptors;
  for (const cv::Mat& img : real.empty() ? synthetic : real) descriptors.push_back(ours.extract(img).descriptors);
  std::vector<double> transform_times;
  double count = 0;
  for (int r = 0; r < repetitions; ++r) {
    for (const cv::Mat& d : descriptors) {
      BowVector bow;
      FeatureVector features;
      const auto start = std::chrono::steady_clock::now();
      vocabulary.transform(d, &bow, &features, 2);
      transform_times.push_back(elapsed_ms(start));
      count += d.rows;
    }
  }
  const Stats transform = summarise(transform_times, count);
  std::printf("%-46s median %6.2f ms  p95 %6.2f ms  features %5.0f\n", "transform (BoW + feature vector)",
              transform.median, transform.p95, transform.mean_count);
  return 0;
}

// Frames per second of the dataset readers (and the synthetic scene, when
// built): each reads its whole sequence N times, as fast as it can.
//
//   mspipe_bench_sensors [--data ../shared/data] [--repeats R]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>

#include <opencv2/videoio.hpp>

#include "euroc_dataset.hpp"
#include "frame_recorder.hpp"
#include "image_sequence.hpp"
#include "synthetic_endoscope.hpp"
#include "tum_rgbd_dataset.hpp"
#include "video_sequence.hpp"

using namespace mspipe;
using namespace mspipe::sensors;
namespace fs = std::filesystem;

namespace {

void measure(const char* name, int repeats, const std::function<std::unique_ptr<FrameSequence>()>& open) {
  std::size_t frames = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) {
    auto seq = open();
    for (std::size_t i = 0;; ++i) {
      auto f = seq->read(i);
      if (!f) break;
      ++frames;
    }
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%-44s %8zu frames %10.1f frames/s\n", name, frames, frames / s);
}

}  // namespace

void measure_synthetic(const char* name, int frames, const synthetic::SyntheticEndoscopeOptions& o) {
  const synthetic::SyntheticEndoscope scene(o);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < frames; ++k) scene.render(static_cast<std::uint64_t>(k));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%-44s %8d frames %10.1f frames/s\n", name, frames, frames / s);
}

int main(int argc, char** argv) {
  fs::path data = fs::path(MSPIPE_SOURCE_DIR) / ".." / "shared" / "data";
  int repeats = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--data")) data = argv[i + 1];
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
  }
  std::printf("synthetic endoscope, 640x480, all outputs (depth, labels, mask, ToF, ground-truth points)\n");
  synthetic::SyntheticEndoscopeOptions mono = synthetic::SyntheticEndoscopeOptions::ideal();
  measure_synthetic("sensors.synthetic_endoscope mono", 100, mono);
  synthetic::SyntheticEndoscopeOptions stereo = mono;
  stereo.stereo = true;
  measure_synthetic("sensors.synthetic_endoscope stereo", 100, stereo);
  synthetic::SyntheticEndoscopeOptions breathing = mono;
  breathing.breathing.enabled = true;
  measure_synthetic("sensors.synthetic_endoscope mono + breathing", 100, breathing);
  // The realistic default (issue 21; docs/synthetic_scene.md): real texture when ../shared/data is found.
  measure_synthetic("sensors.synthetic_endoscope mono realistic", 100, synthetic::SyntheticEndoscopeOptions());
  synthetic::SyntheticEndoscopeOptions realistic_stereo;
  realistic_stereo.stereo = true;
  measure_synthetic("sensors.synthetic_endoscope stereo realistic", 100, realistic_stereo);
  // One realistic effect at a time (mono), against every effect off: what each costs.
  auto one = [](const char* name, auto enable) {
    synthetic::SyntheticEndoscopeOptions o;
    o.switch_off_realism();
    enable(o);
    measure_synthetic(name, 20, o);
  };
  one("  every effect off", [](auto&) {});
  one("  + real texture", [](auto& o) { o.real_texture.enabled = true; });
  one("  + tip light and shadows", [](auto& o) { o.shading.enabled = true; });
  one("  + tip light, no shadows", [](auto& o) {
    o.shading.enabled = true;
    o.shading.shadows = false;
  });
  one("  + realistic instruments", [](auto& o) { o.realistic_tools.enabled = true; });
  one("  + sensor noise", [](auto& o) { o.camera_effects.noise = true; });
  one("  + motion blur", [](auto& o) { o.camera_effects.motion_blur = true; });
  one("  + vignetting", [](auto& o) { o.camera_effects.vignetting = true; });
  one("  + lens distortion", [](auto& o) { o.camera_effects.distortion = true; });
  one("  + auto-exposure", [](auto& o) { o.camera_effects.auto_exposure = true; });
  one("  + depth noise", [](auto& o) { o.depth_noise.enabled = true; });
  one("  + kinematic bias", [](auto& o) { o.kinematic_bias.enabled = true; });

  const fs::path euroc = data / "euroc_v101_micro";
  if (!fs::exists(euroc)) {
    std::fprintf(stderr, "no data at %s (give --data)\n", data.c_str());
    return 1;
  }
  std::printf("readers, %d passes each (decoding included)\n", repeats);
  measure("sensors.euroc mono 752x480 PNG", repeats,
          [&] { return std::make_unique<EurocSequence>(euroc, std::vector<std::string>{"cam0"}); });
  measure("sensors.euroc stereo 752x480 PNG", repeats, [&] {
    return std::make_unique<EurocSequence>(euroc, std::vector<std::string>{"cam0", "cam1"});
  });
  measure("sensors.images folder 752x480 PNG", repeats, [&] {
    ImageSequenceOptions o;
    o.left = (euroc / "mav0/cam0/data").string();
    return std::make_unique<ImageSequence>(o);
  });

  // A TUM RGB-D folder and a video, made here from the EuRoC frames.
  const fs::path tmp = fs::temp_directory_path() / "mspipe-bench-sensors";
  fs::create_directories(tmp);
  {
    EurocSequence seq(euroc, {"cam0"});
    FrameRecorder rec(tmp / "tum", {});
    cv::VideoWriter video((tmp / "v.avi").string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 20, cv::Size(752, 480),
                          false);
    for (std::size_t i = 0; i < seq.size(); ++i) {
      Frame f = *seq.read(i);
      f.depth = cv::Mat(f.image.size(), CV_32F, cv::Scalar(1.0f));
      rec.add(f);
      if (video.isOpened()) video.write(f.image);
    }
    rec.finish();
  }
  measure("sensors.tum_rgbd 752x480 PNG + float depth", repeats,
          [&] { return std::make_unique<TumRgbdSequence>(tmp / "tum", TumRgbdOptions{}); });
  if (fs::exists(tmp / "v.avi") && fs::file_size(tmp / "v.avi") > 0)
    measure("sensors.video MJPG 752x480", repeats,
            [&] { return std::make_unique<VideoSequence>(tmp / "v.avi", CameraModel{}, 0); });
  else
    std::printf("sensors.video: no video writer backend here, skipped\n");
  return 0;
}

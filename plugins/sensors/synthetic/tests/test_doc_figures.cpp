// Renders the pictures of docs/synthetic_scene.md (skipped unless
// MSPIPE_DOC_FIGURES names the output folder):
//   MSPIPE_DOC_FIGURES=docs/images build/bin/mspipe_synthetic_tests --gtest_filter='DocFigures.*'
// The real-tissue texture is never drawn into them (the frames' licence
// forbids copies in the repository): every figure uses the procedural texture.
#include <gtest/gtest.h>

#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "synthetic_endoscope.hpp"

namespace mspipe::synthetic {
namespace {

std::string out_dir() {
  const char* d = std::getenv("MSPIPE_DOC_FIGURES");
  return d ? d : "";
}

SyntheticEndoscopeOptions realistic() {
  SyntheticEndoscopeOptions o;
  o.real_texture.enabled = false;  // licence: no real pixels in the repository's pictures
  o.tof = true;
  return o;
}

cv::Mat label(cv::Mat img, const std::string& text) {  // white on a black outline
  img = img.clone();
  cv::putText(img, text, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, text, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  return img;
}

/// Panels side by side, each scaled to `width` (4:3) and then captioned.
cv::Mat row(const std::vector<std::pair<cv::Mat, std::string>>& panels, int width) {
  std::vector<cv::Mat> scaled;
  for (const auto& [m, text] : panels) {
    cv::Mat s;
    cv::resize(m, s, cv::Size(width, width * 3 / 4), 0, 0, m.cols < width ? cv::INTER_NEAREST : cv::INTER_AREA);
    scaled.push_back(label(s, text));
  }
  cv::Mat out;
  cv::hconcat(scaled, out);
  return out;
}

void save(const std::string& name, const cv::Mat& img) {
  const std::string path = out_dir() + "/" + name;
  ASSERT_TRUE(cv::imwrite(path, img, {cv::IMWRITE_JPEG_QUALITY, 82})) << path;
}

cv::Mat depth_colour(const cv::Mat& depth, double lo, double hi) {
  cv::Mat d8, c;
  depth.convertTo(d8, CV_8U, -255.0 / (hi - lo), 255.0 * hi / (hi - lo));
  cv::applyColorMap(d8, c, cv::COLORMAP_TURBO);
  c.setTo(cv::Scalar(0, 0, 0), depth <= 0);
  return c;
}

class DocFigures : public ::testing::Test {
 protected:
  void SetUp() override {
    if (out_dir().empty()) GTEST_SKIP() << "set MSPIPE_DOC_FIGURES to the output folder";
  }
};

TEST_F(DocFigures, IdealAndRealistic) {
  SyntheticEndoscopeOptions o = realistic();
  const SyntheticEndoscope gen(o), ideal(SyntheticEndoscopeOptions::ideal());
  save("synthetic_ideal_vs_realistic.jpg", row({{ideal.render(150).frame.image, "realism: ideal"},
                                                {gen.render(150).frame.image, "realistic (procedural texture)"}},
                                               400));
}

TEST_F(DocFigures, TipLightHighlightsAndShadows) {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.realism = Realism::kRealistic;
  o.switch_off_realism();
  o.realistic_tools.enabled = true;
  const cv::Mat flat = SyntheticEndoscope(o).render(90).frame.image;
  o.shading.enabled = true;
  const SyntheticEndoscope lit(o);
  const cv::Rect crop(120, 90, 400, 300);
  save("synthetic_tip_light.jpg", row({{flat(crop), "ideal shading"},
                                       {lit.render(90).frame.image(crop), "tip light, frame 90"},
                                       {lit.render(120).frame.image(crop), "frame 120"}},
                                      300));
}

TEST_F(DocFigures, Instruments) {
  SyntheticEndoscopeOptions o = realistic();
  o.camera_effects.noise = false;
  const SyntheticEndoscope gen(o);
  std::vector<std::pair<cv::Mat, std::string>> frames;
  for (std::uint64_t k : {0u, 45u, 200u, 330u})
    frames.push_back({gen.render(k).frame.image, "frame " + std::to_string(k)});
  save("synthetic_instruments.jpg", row(frames, 300));
}

TEST_F(DocFigures, CameraEffects) {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.realism = Realism::kRealistic;
  o.switch_off_realism();
  o.shading.enabled = true;
  o.motion.period_s = 2.0;  // a fast sweep shows the blur
  const cv::Mat base = SyntheticEndoscope(o).render(12).frame.image;
  const cv::Rect zoom(250, 180, 120, 90);
  auto with = [&](auto set) {
    SyntheticEndoscopeOptions q = o;
    set(q.camera_effects);
    return SyntheticEndoscope(q).render(12).frame.image;
  };
  const cv::Mat noise = with([](CameraEffectsOptions& c) { c.noise = true; });
  const cv::Mat blur = with([](CameraEffectsOptions& c) {
    c.motion_blur = true;
    c.exposure_s = 0.03;
  });
  const cv::Mat vignette = with([](CameraEffectsOptions& c) { c.vignetting = true; });
  const cv::Mat distortion = with([](CameraEffectsOptions& c) { c.distortion = true; });
  const cv::Mat exposure = with([](CameraEffectsOptions& c) {
    c.auto_exposure = true;
    c.exposure_target = 150;
  });
  save("synthetic_camera_effects.jpg",
       row({{base(zoom), "none (zoom)"}, {noise(zoom), "sensor noise (zoom)"}, {blur(zoom), "motion blur (zoom)"}},
           300));
  // The distortion's displacement: zero at the centre, growing towards the corners.
  cv::Mat moved;
  cv::absdiff(base, distortion, moved);
  moved.convertTo(moved, -1, 3.0);
  save("synthetic_camera_effects_2.jpg", row({{base, "none"},
                                              {vignette, "vignetting"},
                                              {distortion, "lens distortion"},
                                              {moved, "|distortion - none| x3"},
                                              {exposure, "auto-exposure"}},
                                             240));
}

TEST_F(DocFigures, DepthNoise) {
  SyntheticEndoscopeOptions o = realistic();
  const SyntheticSample s = SyntheticEndoscope(o).render(60);
  SyntheticEndoscopeOptions q = SyntheticEndoscopeOptions::ideal();
  const SyntheticSample i = SyntheticEndoscope(q).render(60);
  cv::Mat tof_ideal, tof_real;
  cv::resize(depth_colour(i.tof.depth, 0.04, 0.12), tof_ideal, cv::Size(448, 342), 0, 0, cv::INTER_NEAREST);
  cv::resize(depth_colour(s.tof.depth, 0.04, 0.12), tof_real, cv::Size(448, 342), 0, 0, cv::INTER_NEAREST);
  save("synthetic_depth_noise.jpg", row({{depth_colour(s.depth_truth, 0.04, 0.12), "depth truth"},
                                         {depth_colour(s.frame.depth, 0.04, 0.12), "RGB-D measurement"},
                                         {tof_ideal, "ToF, ideal"},
                                         {tof_real, "ToF, realistic"}},
                                        300));
}

TEST_F(DocFigures, KinematicNoise) {
  SyntheticEndoscopeOptions o = realistic();
  o.width = 64;
  o.height = 48;
  const SyntheticEndoscope gen(o);
  const SyntheticEndoscope ideal([] {
    SyntheticEndoscopeOptions q = SyntheticEndoscopeOptions::ideal();
    q.width = 64;
    q.height = 48;
    return q;
  }());
  const int w = 900, h = 260, frames = 3600;  // 2 minutes at 30 Hz
  cv::Mat plot(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto y_of = [&](double e) { return static_cast<int>(h / 2 - e / 0.008 * (h / 2 - 10)); };
  cv::line(plot, {0, h / 2}, {w, h / 2}, cv::Scalar(200, 200, 200));
  for (const auto& [g, colour] : {std::pair{&ideal, cv::Scalar(180, 180, 180)}, {&gen, cv::Scalar(200, 60, 20)}}) {
    cv::Point prev(-1, -1);
    for (int k = 0; k < frames; k += 3) {
      const double e = g->kinematic_pose(k).T_world_camera.translation().x() - g->groundtruth_pose(k).translation().x();
      const cv::Point p(k * w / frames, y_of(e));
      if (prev.x >= 0) cv::line(plot, prev, p, colour, 1, cv::LINE_8);  // no anti-aliasing: a small PNG
      prev = p;
    }
  }
  cv::putText(plot,
              "x error of kinematics (m), 120 s; grey: ideal (white 1 mm), blue: realistic (drifting bias + white)",
              cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_8);
  cv::putText(plot, "+8 mm", cv::Point(4, 24 + 10), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1);
  cv::putText(plot, "-8 mm", cv::Point(4, h - 6), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1);
  ASSERT_TRUE(cv::imwrite(out_dir() + "/synthetic_kinematic_noise.png", plot, {cv::IMWRITE_PNG_COMPRESSION, 9}));
}

}  // namespace
}  // namespace mspipe::synthetic

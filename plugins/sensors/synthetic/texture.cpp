#include "texture.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "mspipe/payloads/surgical_labels.hpp"

namespace mspipe::synthetic {
namespace {

/// Base tissue colour (BGR) of each Table 7.1 structure: what it looks like, not its label colour.
cv::Vec3f base_colour(int label) {
  static const std::vector<std::pair<std::string, cv::Vec3f>> colours = {
      {"background", {70, 85, 175}}, {"pelvic_bone", {185, 200, 215}},  {"pelvic_floor", {55, 60, 160}},
      {"fat", {95, 185, 225}},       {"vas_deferens", {135, 150, 210}}, {"ureter", {165, 185, 225}},
      {"bladder", {140, 130, 205}},  {"bladder_neck", {110, 110, 190}}, {"prostate", {80, 95, 175}},
  };
  const std::string& name = surgical_labels()[static_cast<std::size_t>(label)].name;
  for (const auto& [n, c] : colours)
    if (n == name) return c;
  return {70, 85, 175};
}

/// Smooth noise in [-1, 1]: uniform random values on a coarse grid, upsampled bicubically.
cv::Mat smooth_noise(cv::Size size, int cell, std::mt19937_64& rng) {
  cv::Mat coarse(size.height / cell + 3, size.width / cell + 3, CV_32FC1);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (int r = 0; r < coarse.rows; ++r)
    for (int c = 0; c < coarse.cols; ++c) coarse.at<float>(r, c) = u(rng);
  cv::Mat fine;
  cv::resize(coarse, fine, cv::Size(coarse.cols * cell, coarse.rows * cell), 0, 0, cv::INTER_CUBIC);
  return fine(cv::Rect(cell, cell, size.width, size.height)).clone();
}

void draw_vessel(cv::Mat& img, cv::Point2d p, double angle, double width, int depth, std::mt19937_64& rng,
                 const cv::Scalar& colour) {
  std::normal_distribution<double> turn(0.0, 0.25);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int steps = 8 + static_cast<int>(u(rng) * 14);
  const double step = 6.0 + 6.0 * width;
  for (int s = 0; s < steps && width >= 0.6; ++s) {
    angle += turn(rng);
    const cv::Point2d q = p + step * cv::Point2d(std::cos(angle), std::sin(angle));
    cv::line(img, cv::Point(cvRound(p.x * 4), cvRound(p.y * 4)), cv::Point(cvRound(q.x * 4), cvRound(q.y * 4)), colour,
             std::max(1, cvRound(width)), cv::LINE_AA, 2);
    p = q;
    if (depth > 0 && u(rng) < 0.18) {
      const double side = u(rng) < 0.5 ? -1.0 : 1.0;
      draw_vessel(img, p, angle + side * (0.5 + 0.6 * u(rng)), width * 0.65, depth - 1, rng, colour);
    }
    width *= 0.96;
  }
}

}  // namespace

cv::Size TissueTexture::size_for(const Scene& scene, const TextureOptions& options) {
  const double w_m = 2 * scene.options().half_width_m, h_m = 2 * scene.options().half_depth_m;
  return {static_cast<int>(std::ceil(w_m / options.texel_m)) + 1,
          static_cast<int>(std::ceil(h_m / options.texel_m)) + 1};
}

void TissueTexture::init_frame(const Scene& scene, const TextureOptions& options) {
  x0_ = static_cast<float>(scene.x_min());
  y0_ = static_cast<float>(scene.y_min());
  inv_texel_ = static_cast<float>(1.0 / options.texel_m);
}

cv::Mat TissueTexture::organ_colours(const Scene& scene, const TextureOptions& options) const {
  const cv::Size size = size_for(scene, options);
  const int w = size.width, h = size.height;
  // Organ colours at half resolution (the label function is the costly part), then upsampled.
  const int hw = (w + 1) / 2, hh = (h + 1) / 2;
  cv::Mat base(hh, hw, CV_32FC3);
  cv::parallel_for_(cv::Range(0, hh), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r)
      for (int c = 0; c < hw; ++c)
        base.at<cv::Vec3f>(r, c) = base_colour(
            scene.label_at(scene.x_min() + 2 * c * options.texel_m, scene.y_min() + 2 * r * options.texel_m));
  });
  cv::GaussianBlur(base, base, cv::Size(0, 0), 1.5);
  cv::Mat colour;
  cv::resize(base, colour, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
  return colour;
}

TissueTexture::TissueTexture(const Scene& scene, const TextureOptions& options, const cv::Mat& real_atlas,
                             double organ_tint) {
  init_frame(scene, options);
  const cv::Mat base = organ_colours(scene, options);
  CV_Assert(real_atlas.size() == base.size() && real_atlas.type() == CV_8UC3);
  cv::Mat real;
  real_atlas.convertTo(real, CV_32FC3);
  const cv::Scalar mean = cv::mean(real);
  // Per channel: real x ((1 - tint) + tint x base / mean(real)): the organ's hue, the real frames' detail.
  std::vector<cv::Mat> r, b;
  cv::split(real, r);
  cv::split(base, b);
  const float tint = static_cast<float>(organ_tint);
  for (int c = 0; c < 3; ++c) r[c] = r[c].mul((1.0f - tint) + (tint / static_cast<float>(mean[c])) * b[c]);
  cv::merge(r, real);
  real.convertTo(image_, CV_8UC3);
}

void TissueTexture::build_relief(double strength, std::uint64_t seed) {
  if (strength <= 0) return;
  cv::Mat grey, fine, coarse;
  cv::cvtColor(image_, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_32F, 1.0 / 255.0);
  // Fine detail of the texture (bright = raised) plus a little isotropic noise, a few texels across.
  cv::GaussianBlur(grey, fine, cv::Size(0, 0), 1.5);
  cv::GaussianBlur(grey, coarse, cv::Size(0, 0), 8.0);
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 29);
  cv::Mat height = (fine - coarse) + 0.03f * smooth_noise(grey.size(), 6, rng);
  cv::Mat gx, gy;
  cv::Sobel(height, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(height, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  const float k = static_cast<float>(3.0 * strength);  // texel units -> slopes of about 0.1-0.3
  cv::merge(std::vector<cv::Mat>{k * gx, k * gy}, relief_);
}

TissueTexture::TissueTexture(const Scene& scene, const TextureOptions& options) {
  init_frame(scene, options);
  cv::Mat colour = organ_colours(scene, options);
  const int w = colour.cols, h = colour.rows;

  if (options.detailed) {
    std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ull + 17);
    // Mottling at three scales, modulating brightness and a little the hue.
    cv::Mat m = 0.55f * smooth_noise(colour.size(), 64, rng) + 0.30f * smooth_noise(colour.size(), 16, rng) +
                0.15f * smooth_noise(colour.size(), 5, rng);
    cv::Mat hue = smooth_noise(colour.size(), 40, rng);
    std::vector<cv::Mat> ch;
    cv::split(colour, ch);
    ch[0] = ch[0].mul(1.0f + 0.30f * m) + 10.0f * hue;
    ch[1] = ch[1].mul(1.0f + 0.35f * m);
    ch[2] = ch[2].mul(1.0f + 0.22f * m) - 8.0f * hue;
    cv::merge(ch, colour);

    // Vessels: dark red branching trees, thick and thin, drawn into a mask then blended.
    cv::Mat vessels(h, w, CV_8UC1, cv::Scalar(0));
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const int trees = static_cast<int>(w * h / 25000);
    for (int i = 0; i < trees; ++i) {
      draw_vessel(vessels, {u(rng) * w, u(rng) * h}, u(rng) * 2 * M_PI, 1.5 + 5.0 * u(rng) * u(rng), 4, rng,
                  cv::Scalar(150 + 105 * u(rng)));
    }
    // Small high-contrast spots (petechiae, fat lobules).
    for (int i = 0; i < trees * 6; ++i)
      cv::circle(vessels, cv::Point(cvRound(u(rng) * w * 4), cvRound(u(rng) * h * 4)), cvRound(4 * (1 + 3 * u(rng))),
                 cv::Scalar(120 + 135 * u(rng)), cv::FILLED, cv::LINE_AA, 2);
    cv::Mat vf;
    vessels.convertTo(vf, CV_32F, 1.0 / 255.0);
    const cv::Vec3f vessel_colour(35, 30, 110);
    colour.forEach<cv::Vec3f>([&](cv::Vec3f& p, const int* pos) {
      const float a = vf.at<float>(pos[0], pos[1]);
      p = (1.0f - a) * p + a * vessel_colour;
    });
  }
  colour.convertTo(image_, CV_8UC3);
}

Eigen::Vector3f TissueTexture::sample(float u, float v) const {
  u = std::clamp(u, 0.0f, static_cast<float>(image_.cols - 1) - 1e-3f);
  v = std::clamp(v, 0.0f, static_cast<float>(image_.rows - 1) - 1e-3f);
  const int x = static_cast<int>(u), y = static_cast<int>(v);
  const float fx = u - x, fy = v - y;
  const cv::Vec3b* r0 = image_.ptr<cv::Vec3b>(y) + x;
  const cv::Vec3b* r1 = image_.ptr<cv::Vec3b>(y + 1) + x;
  Eigen::Vector3f out;
  for (int k = 0; k < 3; ++k) {
    const float top = r0[0][k] + fx * (r0[1][k] - r0[0][k]);
    const float bottom = r1[0][k] + fx * (r1[1][k] - r1[0][k]);
    out[k] = top + fy * (bottom - top);
  }
  return out;
}

}  // namespace mspipe::synthetic

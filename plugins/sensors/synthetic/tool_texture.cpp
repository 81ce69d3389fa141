#include "tool_texture.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace mspipe::synthetic {
namespace {

// Where the text sits: along the shaft [s0, s1] m, around it [a0, a1] (a strip on one side).
constexpr float kTextS0 = 0.022f, kTextS1 = 0.062f, kTextA0 = 0.08f, kTextA1 = 0.30f;

cv::Mat text_strip(const char* text) {
  cv::Mat m(48, 520, CV_8UC1, cv::Scalar(0));
  cv::putText(m, text, cv::Point(6, 36), cv::FONT_HERSHEY_DUPLEX, 1.15, cv::Scalar(255), 2, cv::LINE_AA);
  cv::GaussianBlur(m, m, cv::Size(3, 3), 0);
  return m;
}

float band(float s, float lo, float hi) { return s >= lo && s <= hi ? 1.0f : 0.0f; }

}  // namespace

ToolTexture::ToolTexture() {
  // Generic markings (no maker's name): size, part and lot numbers.
  text_[0] = text_strip("8mm  420093-12  LOT 7N41");
  text_[1] = text_strip("5mm  33310 ML  LOT 2B07");
}

bool ToolTexture::metal(ToolStyle style, float s) {
  return style == ToolStyle::kLaparoscopic || s < 0.0075f;  // the robotic shaft's distal clevis is bare metal
}

Eigen::Vector3f ToolTexture::shaft(ToolStyle style, float s, float a) const {
  const int k = static_cast<int>(style);
  Eigen::Vector3f base, ink;
  float ring = 0;
  if (style == ToolStyle::kRobotic) {
    base = s < 0.0075f ? Eigen::Vector3f(140, 143, 148) : Eigen::Vector3f(30, 30, 33);
    ink = Eigen::Vector3f(215, 215, 210);
    ring = band(s, 0.010f, 0.0135f) + band(s, 0.072f, 0.074f);
  } else {
    base = Eigen::Vector3f(118, 121, 127);
    ink = Eigen::Vector3f(25, 25, 28);
    // Depth marks every 10 mm from 30 mm on, as on laparoscopic shafts.
    for (float m = 0.07f; m < 0.2f; m += 0.01f) ring += band(s, m, m + 0.0012f);
    ring += band(s, 0.004f, 0.009f);  // the insulation's dark end
  }
  float text = 0;
  if (s >= kTextS0 && s <= kTextS1 && a >= kTextA0 && a <= kTextA1) {
    const cv::Mat& t = text_[k];
    // Text reads along the shaft: columns along s, rows around it.
    const int c = std::clamp(static_cast<int>((s - kTextS0) / (kTextS1 - kTextS0) * t.cols), 0, t.cols - 1);
    const int r = std::clamp(static_cast<int>((a - kTextA0) / (kTextA1 - kTextA0) * t.rows), 0, t.rows - 1);
    text = t.at<std::uint8_t>(r, c) / 255.0f;
  }
  const float w = std::min(1.0f, ring + text);
  return (1.0f - w) * base + w * ink;
}

}  // namespace mspipe::synthetic

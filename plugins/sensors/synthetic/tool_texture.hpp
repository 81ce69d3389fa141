// How surgical instruments look: black robotic shafts with a metal clevis,
// white rings and printed text, and grey laparoscopic shafts with depth marks;
// albedo as a function of the position on the shaft.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>

namespace mspipe::synthetic {

enum class ToolStyle : std::uint8_t {
  kRobotic = 0,       ///< 8 mm black shaft, metal clevis, white rings, white text
  kLaparoscopic = 1,  ///< 5 mm grey metal shaft, black depth marks, dark text
};

class ToolTexture {
 public:
  ToolTexture();
  /// Albedo (BGR, 0-255) of the shaft at `s` metres from the jaws' pivot
  /// towards the trocar and `a` in [0, 1) around it.
  Eigen::Vector3f shaft(ToolStyle style, float s, float a) const;
  /// Brushed metal of the jaws.
  Eigen::Vector3f jaw() const { return {150, 153, 158}; }
  /// Whether the shaft is metal at s (sharper, stronger highlights) or plastic-coated.
  static bool metal(ToolStyle style, float s);

 private:
  cv::Mat text_[2];  ///< CV_8UC1 printed text strips, 255 = ink
};

}  // namespace mspipe::synthetic

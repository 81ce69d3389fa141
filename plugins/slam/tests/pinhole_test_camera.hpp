// The plain camera of the SLAM's unit tests that need no scene: 640 x 480
// pixels, f = 500 px, centred principal point, no distortion.
#pragma once

#include "mspipe/payloads/camera_model.hpp"

namespace mspipe::slam::testing {

inline CameraModel pinhole_test_model() {
  CameraModel m;
  m.width = 640;
  m.height = 480;
  m.fx = m.fy = 500;
  m.cx = 320;
  m.cy = 240;
  return m;
}

}  // namespace mspipe::slam::testing

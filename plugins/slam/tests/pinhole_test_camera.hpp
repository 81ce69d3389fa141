// The plain camera of the SLAM's unit tests that need no scene: 640 x 480
// pixels, f = 500 px, centred principal point, no distortion, monocular.
#pragma once

#include "slam_frame.hpp"

namespace mspipe::slam::testing {

inline SlamCamera pinhole_test_camera() {
  CameraModel m;
  m.width = 640;
  m.height = 480;
  m.fx = m.fy = 500;
  m.cx = 320;
  m.cy = 240;
  return make_slam_camera(m, 0.0, 40.0);
}

}  // namespace mspipe::slam::testing

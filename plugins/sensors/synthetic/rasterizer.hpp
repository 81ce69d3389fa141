// A z-buffer triangle rasteriser for pinhole cameras (no distortion).
//
// Pixel (u, v) samples the image plane at its centre, the integer coordinates
// (u, v), the convention of CameraModel::project(). Depth (the camera-frame z)
// is interpolated perspective-correctly (1/z is linear in the image), so a
// back-projected pixel lies exactly on its triangle's plane.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "mspipe/payloads/camera_model.hpp"

namespace mspipe::synthetic {

struct RasterBuffers {
  cv::Mat depth;  ///< CV_32FC1 camera-frame z in metres, 0 where no triangle covers the pixel
  cv::Mat tri;    ///< CV_32SC1 index of the visible triangle, -1 where none
  cv::Mat bary;   ///< CV_32FC2 perspective-correct weights of the triangle's vertices 1 and 2
};

/// Rasterises `triangles` over vertices given in the camera frame (z forward).
/// Triangles with a vertex closer than `near_m` are skipped (no clipping).
/// Rows are processed in parallel; the result does not depend on the threads.
void rasterize(const CameraModel& camera, const std::vector<Eigen::Vector3f>& vertices_camera,
               const std::vector<Eigen::Vector3i>& triangles, RasterBuffers& out, float near_m = 0.002f);

}  // namespace mspipe::synthetic

// The part of a model visible from a camera (z-buffer over its triangles), as
// the thesis extracts before registering (section 6.1.2). Pinhole camera,
// OpenCV convention (x right, y down, z forward); lengths in the mesh's unit.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "mspipe/payloads/mesh.hpp"

namespace mspipe::registration {

struct VisibilityCamera {
  Eigen::Isometry3d T_model_camera = Eigen::Isometry3d::Identity();  ///< camera pose in the model frame
  double fx = 500, fy = 500, cx = 320, cy = 240;
  int width = 640, height = 480;
  double near = 0.0;           ///< closer vertices are invisible (mesh unit)
  double depth_tolerance = 0;  ///< a vertex is visible within this of the z-buffer; 0: 1% of its depth
  std::string validate() const;
};

/// Vertices in front of the camera, inside the image and not occluded; the
/// triangles whose three corners are visible. Attributes are carried over.
TriangleMesh visible_surface(const TriangleMesh& mesh, const VisibilityCamera& camera);

}  // namespace mspipe::registration

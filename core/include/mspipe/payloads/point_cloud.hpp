// A point cloud (PCL) with optional per-point labels. Include only where PCL is
// used: it pulls PCL's headers (link the target to PCL common).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "mspipe/payload.hpp"

namespace mspipe {

struct PointCloud {
  using Point = pcl::PointXYZRGBNormal;
  using Cloud = pcl::PointCloud<Point>;

  double timestamp = 0.0;
  Cloud::ConstPtr points;             ///< never null on an emitted cloud
  std::vector<std::uint16_t> labels;  ///< per point class id, empty or points->size()
  bool has_normals = false;           ///< whether the normal fields are meaningful
  std::string frame = "world";
  std::string unit = "m";
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::PointCloud, "mspipe.PointCloud")

// A triangle mesh with optional per-vertex normals, colours and labels (a
// pre-operative organ model whose structures carry class ids).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mspipe/payload.hpp"

namespace mspipe {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;                ///< vertex indices, counter-clockwise seen from outside
  std::vector<Eigen::Vector3f> normals;                  ///< per vertex, empty or vertices.size()
  std::vector<std::array<std::uint8_t, 3>> colours_rgb;  ///< per vertex, empty or vertices.size()
  std::vector<std::uint16_t> labels;                     ///< per vertex class id, empty or vertices.size()
  std::vector<std::string> label_names;                  ///< label_names[id], when known
  std::string frame = "model";
  std::string unit = "m";

  /// Whether every optional attribute has one entry per vertex and every
  /// triangle indexes existing vertices.
  bool consistent() const {
    const auto n = vertices.size();
    if (!normals.empty() && normals.size() != n) return false;
    if (!colours_rgb.empty() && colours_rgb.size() != n) return false;
    if (!labels.empty() && labels.size() != n) return false;
    for (const auto& t : triangles)
      for (int i = 0; i < 3; ++i)
        if (t[i] < 0 || static_cast<std::size_t>(t[i]) >= n) return false;
    return true;
  }
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::TriangleMesh, "mspipe.TriangleMesh")

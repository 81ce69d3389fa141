// Smoothing a segmented model by Poisson surface reconstruction (PCL), as the
// thesis does before registering (section 6.1.2: it removes the staircase and
// segmentation artefacts, then the normals are recomputed). Poisson closes the
// surface, so the result is trimmed back to where the input was, and every new
// vertex takes the label of the nearest input vertex. Lengths in the mesh's unit.
#pragma once

#include <optional>
#include <string>

#include "mspipe/payloads/mesh.hpp"

namespace mspipe::registration {

struct PoissonOptions {
  int depth = 8;                  ///< octree depth: the result's resolution is about the model's extent / 2^depth
  double point_weight = 4.0;      ///< screening: how strongly the surface interpolates the vertices (0: pure Poisson)
  double samples_per_node = 1.5;  ///< larger values smooth noisy input more
  /// Output vertices farther than this from every input vertex are dropped (with their triangles): they are
  /// Poisson's closing hull, not the model. 0: 2 x the input's median edge length.
  double trim_distance = 0.0;
  /// Validation: nullopt, or the field, its value and the violated bound.
  std::string validate() const;
};

/// Needs triangles or per-vertex normals (oriented outwards, towards the camera
/// side). Returns a triangle mesh with vertex normals and, when the input has
/// them, labels, label names and colours. Throws std::invalid_argument.
TriangleMesh poisson_smooth(const TriangleMesh& mesh, const PoissonOptions& options);

}  // namespace mspipe::registration

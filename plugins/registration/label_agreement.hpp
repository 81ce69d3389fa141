// How well a labelled cloud's labels agree with a labelled model at the same
// place: for each point, the nearest model vertex within max_distance and
// whether it carries the point's label. Used to score a semantic SLAM map
// against the synthetic scene's labelled mesh (its ground truth), before any
// label-aware registration relies on those labels.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace mspipe::registration {

struct LabelAgreementOptions {
  double max_distance = 0.005;  ///< a point farther than this from every vertex is unmatched (clouds' unit), > 0
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct LabelAgreement {
  std::size_t points = 0;    ///< points given
  std::size_t matched = 0;   ///< with a vertex within max_distance
  std::size_t agreeing = 0;  ///< of those, whose nearest vertex has the point's label
  struct Counts {
    std::size_t matched = 0, agreeing = 0;
  };
  std::map<int, Counts> per_label;  ///< by the point's label (the map's claim): its precision
  double agreement() const { return matched ? static_cast<double>(agreeing) / static_cast<double>(matched) : 0.0; }
};

/// Throws std::invalid_argument for invalid options or sizes that differ
/// (labels per point, labels per vertex).
LabelAgreement label_agreement(const std::vector<Eigen::Vector3d>& points, const std::vector<std::uint16_t>& labels,
                               const std::vector<Eigen::Vector3d>& vertices,
                               const std::vector<std::uint16_t>& vertex_labels,
                               const LabelAgreementOptions& options = {});

}  // namespace mspipe::registration

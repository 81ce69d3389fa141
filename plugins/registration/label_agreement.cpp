#include "label_agreement.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace mspipe::registration {

std::string LabelAgreementOptions::validate() const {
  std::ostringstream why;
  if (!(max_distance > 0) || !std::isfinite(max_distance)) why << "max_distance = " << max_distance << " must be > 0";
  return why.str();
}

namespace {

// A hash grid of cell max_distance: the nearest vertex within that distance is
// in the 27 cells around the point's (linear time, no k-d tree templates).
struct CellKey {
  std::int64_t x, y, z;
  bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct CellHash {
  std::size_t operator()(const CellKey& k) const {
    return static_cast<std::size_t>(k.x * 73856093LL ^ k.y * 19349663LL ^ k.z * 83492791LL);
  }
};

CellKey cell_of(const Eigen::Vector3d& p, double cell) {
  return {static_cast<std::int64_t>(std::floor(p.x() / cell)), static_cast<std::int64_t>(std::floor(p.y() / cell)),
          static_cast<std::int64_t>(std::floor(p.z() / cell))};
}

}  // namespace

LabelAgreement label_agreement(const std::vector<Eigen::Vector3d>& points, const std::vector<std::uint16_t>& labels,
                               const std::vector<Eigen::Vector3d>& vertices,
                               const std::vector<std::uint16_t>& vertex_labels, const LabelAgreementOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument("LabelAgreementOptions: " + problem);
  if (labels.size() != points.size())
    throw std::invalid_argument("label_agreement: " + std::to_string(labels.size()) + " labels for " +
                                std::to_string(points.size()) + " points");
  if (vertex_labels.size() != vertices.size())
    throw std::invalid_argument("label_agreement: " + std::to_string(vertex_labels.size()) + " labels for " +
                                std::to_string(vertices.size()) + " vertices");
  const double cell = options.max_distance;
  std::unordered_map<CellKey, std::vector<std::size_t>, CellHash> grid;
  for (std::size_t v = 0; v < vertices.size(); ++v)
    if (vertices[v].allFinite()) grid[cell_of(vertices[v], cell)].push_back(v);

  LabelAgreement out;
  out.points = points.size();
  const double max2 = options.max_distance * options.max_distance;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    const CellKey c = cell_of(points[i], cell);
    double best = std::numeric_limits<double>::infinity();
    std::size_t nearest = 0;
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find({c.x + dx, c.y + dy, c.z + dz});
          if (it == grid.end()) continue;
          for (std::size_t v : it->second) {
            const double d2 = (vertices[v] - points[i]).squaredNorm();
            if (d2 < best) best = d2, nearest = v;
          }
        }
    if (!(best <= max2)) continue;
    LabelAgreement::Counts& per = out.per_label[labels[i]];
    ++out.matched;
    ++per.matched;
    if (vertex_labels[nearest] == labels[i]) {
      ++out.agreeing;
      ++per.agreeing;
    }
  }
  return out;
}

}  // namespace mspipe::registration

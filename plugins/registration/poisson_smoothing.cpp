// Poisson smoothing (see poisson_smoothing.hpp). PCL's Poisson (precompiled
// for pcl::PointNormal) is used here only.
#include "poisson_smoothing.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/surface/poisson.h>

#include "model_io.hpp"

namespace mspipe::registration {
namespace {

double median_spacing(const TriangleMesh& mesh, const pcl::KdTreeFLANN<pcl::PointXYZ>& tree,
                      const pcl::PointCloud<pcl::PointXYZ>& xyz) {
  std::vector<double> lengths;
  if (!mesh.triangles.empty()) {
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) lengths.push_back((mesh.vertices[t[k]] - mesh.vertices[t[(k + 1) % 3]]).norm());
  } else {
    pcl::Indices idx(2);
    std::vector<float> d2(2);
    for (const auto& p : xyz.points)
      if (tree.nearestKSearch(p, 2, idx, d2) == 2) lengths.push_back(std::sqrt(d2[1]));
  }
  if (lengths.empty()) return 0;
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  return lengths[lengths.size() / 2];
}

}  // namespace

std::string PoissonOptions::validate() const {
  auto bad = [](const std::string& field, double value, const std::string& bound) {
    return field + " = " + std::to_string(value) + " must be " + bound;
  };
  if (depth < 2 || depth > 14) return bad("depth", depth, "in [2, 14]");
  if (!(point_weight >= 0)) return bad("point_weight", point_weight, ">= 0");
  if (!(samples_per_node >= 1)) return bad("samples_per_node", samples_per_node, ">= 1");
  if (!(trim_distance >= 0)) return bad("trim_distance", trim_distance, ">= 0");
  return {};
}

TriangleMesh poisson_smooth(const TriangleMesh& mesh, const PoissonOptions& options) {
  if (const auto problem = options.validate(); !problem.empty())
    throw std::invalid_argument("Poisson smoothing: " + problem);
  if (mesh.vertices.size() < 10) throw std::invalid_argument("Poisson smoothing needs at least 10 vertices");
  TriangleMesh input = mesh;
  if (input.normals.size() != input.vertices.size()) {
    if (input.triangles.empty())
      throw std::invalid_argument("Poisson smoothing needs triangles or vertex normals (none in the model)");
    compute_vertex_normals(input);
  }
  pcl::PointCloud<pcl::PointNormal>::Ptr oriented(new pcl::PointCloud<pcl::PointNormal>);
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz(new pcl::PointCloud<pcl::PointXYZ>);
  for (std::size_t i = 0; i < input.vertices.size(); ++i) {
    const Eigen::Vector3f& v = input.vertices[i];
    const Eigen::Vector3f& n = input.normals[i];
    xyz->push_back(pcl::PointXYZ(v.x(), v.y(), v.z()));
    if (!n.allFinite() || n.squaredNorm() == 0) continue;  // isolated vertices carry no orientation
    pcl::PointNormal p;
    p.getVector3fMap() = v;
    p.getNormalVector3fMap() = n.normalized();
    oriented->push_back(p);
  }
  if (oriented->size() < 10) throw std::invalid_argument("Poisson smoothing: fewer than 10 vertices with a normal");

  pcl::Poisson<pcl::PointNormal> poisson;
  poisson.setDepth(options.depth);
  poisson.setPointWeight(static_cast<float>(options.point_weight));
  poisson.setSamplesPerNode(static_cast<float>(options.samples_per_node));
  poisson.setInputCloud(oriented);
  pcl::PointCloud<pcl::PointNormal> surface;
  std::vector<pcl::Vertices> polygons;
  poisson.reconstruct(surface, polygons);

  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(xyz);
  const double trim = options.trim_distance > 0 ? options.trim_distance : 2.0 * median_spacing(input, tree, *xyz);
  const float trim2 = static_cast<float>(trim * trim);
  TriangleMesh out;
  out.frame = mesh.frame;
  out.unit = mesh.unit;
  out.label_names = mesh.label_names;
  const bool labelled = mesh.labels.size() == mesh.vertices.size();
  const bool coloured = mesh.colours_rgb.size() == mesh.vertices.size();
  std::vector<int> remap(surface.size(), -1), nearest(surface.size(), -1);
  pcl::Indices idx(1);
  std::vector<float> d2(1);
  for (std::size_t i = 0; i < surface.size(); ++i) {
    const pcl::PointXYZ q(surface[i].x, surface[i].y, surface[i].z);
    if (!std::isfinite(q.x) || tree.nearestKSearch(q, 1, idx, d2) != 1 || d2[0] > trim2) continue;
    remap[i] = static_cast<int>(out.vertices.size());
    nearest[i] = idx[0];
    out.vertices.emplace_back(q.x, q.y, q.z);
    if (labelled) out.labels.push_back(mesh.labels[idx[0]]);
    if (coloured) out.colours_rgb.push_back(mesh.colours_rgb[idx[0]]);
  }
  for (const pcl::Vertices& poly : polygons) {
    if (poly.vertices.size() < 3) continue;
    // Fan-triangulate; keep a triangle only when all its corners survived the trim.
    for (std::size_t k = 2; k < poly.vertices.size(); ++k) {
      const int a = remap[poly.vertices[0]], b = remap[poly.vertices[k - 1]], c = remap[poly.vertices[k]];
      if (a >= 0 && b >= 0 && c >= 0) out.triangles.emplace_back(a, b, c);
    }
  }
  if (out.triangles.empty()) throw std::invalid_argument("Poisson smoothing produced no surface near the model");
  // Drop vertices no kept triangle uses (trim leftovers), then recompute the normals.
  std::vector<int> used(out.vertices.size(), -1);
  TriangleMesh compact;
  compact.frame = out.frame;
  compact.unit = out.unit;
  compact.label_names = out.label_names;
  std::vector<int> source_vertex;  // input vertex nearest to each compact vertex
  std::vector<int> out_to_input(out.vertices.size(), -1);
  for (std::size_t i = 0; i < surface.size(); ++i)
    if (remap[i] >= 0) out_to_input[remap[i]] = nearest[i];
  for (auto& t : out.triangles)
    for (int k = 0; k < 3; ++k) {
      int& u = used[t[k]];
      if (u < 0) {
        u = static_cast<int>(compact.vertices.size());
        compact.vertices.push_back(out.vertices[t[k]]);
        if (labelled) compact.labels.push_back(out.labels[t[k]]);
        if (coloured) compact.colours_rgb.push_back(out.colours_rgb[t[k]]);
        source_vertex.push_back(out_to_input[t[k]]);
      }
      t[k] = u;
    }
  compact.triangles = std::move(out.triangles);
  compute_vertex_normals(compact);
  // Keep the input's orientation: flip the winding when most normals disagree with the input's.
  int agree = 0, disagree = 0;
  for (std::size_t i = 0; i < compact.vertices.size(); ++i) {
    const float d = compact.normals[i].dot(input.normals[source_vertex[i]]);
    if (d > 0) ++agree;
    if (d < 0) ++disagree;
  }
  if (disagree > agree) {
    for (auto& t : compact.triangles) std::swap(t[1], t[2]);
    for (auto& n : compact.normals) n = -n;
  }
  return compact;
}

}  // namespace mspipe::registration

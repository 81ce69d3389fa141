// The PCL-heavy part of the plugin (filters, search, segmentation, features
// templates) is kept to this one translation unit.
#include "peg_ring.hpp"
#include "torus_fit.hpp"

#include <algorithm>
#include <cmath>

#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

namespace mspipe::segmentation {
namespace {

using CloudRGB = pcl::PointCloud<pcl::PointXYZRGB>;

void hsv(const pcl::PointXYZRGB& p, double& h, double& s, double& v) {
  const double r = p.r / 255.0, g = p.g / 255.0, b = p.b / 255.0;
  const double hi = std::max({r, g, b}), lo = std::min({r, g, b}), d = hi - lo;
  v = hi;
  s = hi > 0 ? d / hi : 0.0;
  if (d <= 0) {
    h = 0;
  } else if (hi == r) {
    h = 60.0 * std::fmod((g - b) / d + 6.0, 6.0);
  } else if (hi == g) {
    h = 60.0 * ((b - r) / d + 2.0);
  } else {
    h = 60.0 * ((r - g) / d + 4.0);
  }
}

struct Fit {
  bool ok = false;
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
};

// The fits run in millimetres: PCL 1.13's SampleConsensusModelCircle3D
// rejects every sample whose cross product has a squared norm below float
// precision (1e-5), which is every sample of a centimetre-sized ring in metres.
constexpr double kFitScale = 1000.0;

CloudRGB::Ptr scaled(const CloudRGB& cloud) {
  auto out = std::make_shared<CloudRGB>(cloud);
  for (auto& p : out->points) {
    p.x *= static_cast<float>(kFitScale);
    p.y *= static_cast<float>(kFitScale);
    p.z *= static_cast<float>(kFitScale);
  }
  return out;
}

Fit fit_circle(const CloudRGB::Ptr& cluster, const PegRingOptions& o) {
  pcl::SACSegmentation<pcl::PointXYZRGB> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_CIRCLE3D);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(o.ring_distance_m * kFitScale);
  seg.setRadiusLimits(o.ring_radius_min_m * kFitScale, o.ring_radius_max_m * kFitScale);
  seg.setMaxIterations(o.ransac_iterations);
  seg.setInputCloud(scaled(*cluster));
  Fit f;
  seg.segment(f.inliers, f.coefficients);
  f.ok = f.coefficients.values.size() == 7 && !f.inliers.indices.empty();
  if (f.ok) {
    for (int i = 0; i < 4; ++i) f.coefficients.values[static_cast<std::size_t>(i)] /= kFitScale;  // centre, radius
    const double r = f.coefficients.values[3];
    f.ok = r >= o.ring_radius_min_m && r <= o.ring_radius_max_m;
  }
  return f;
}

Fit fit_cylinder(const CloudRGB::Ptr& cluster, const PegRingOptions& o) {
  const CloudRGB::Ptr mm = scaled(*cluster);
  pcl::NormalEstimation<pcl::PointXYZRGB, pcl::Normal> ne;
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZRGB>>();
  ne.setSearchMethod(tree);
  ne.setInputCloud(mm);
  ne.setRadiusSearch(o.normal_radius_m * kFitScale);
  auto normals = std::make_shared<pcl::PointCloud<pcl::Normal>>();
  ne.compute(*normals);
  pcl::SACSegmentationFromNormals<pcl::PointXYZRGB, pcl::Normal> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_CYLINDER);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setNormalDistanceWeight(0.1);
  seg.setDistanceThreshold(o.peg_distance_m * kFitScale);
  seg.setRadiusLimits(o.peg_radius_min_m * kFitScale, o.peg_radius_max_m * kFitScale);
  seg.setMaxIterations(o.ransac_iterations);
  seg.setInputCloud(mm);
  seg.setInputNormals(normals);
  Fit f;
  seg.segment(f.inliers, f.coefficients);
  f.ok = f.coefficients.values.size() == 7 && !f.inliers.indices.empty();
  if (f.ok) {
    for (int i : {0, 1, 2, 6}) f.coefficients.values[static_cast<std::size_t>(i)] /= kFitScale;  // axis point, radius
    const double r = f.coefficients.values[6];
    f.ok = r >= o.peg_radius_min_m && r <= o.peg_radius_max_m;
  }
  return f;
}

}  // namespace

bool ColourClass::contains(const pcl::PointXYZRGB& p) const {
  double h, s, v;
  hsv(p, h, s, v);
  if (s < min_saturation || v < min_value) return false;
  return hue_min_deg <= hue_max_deg ? (h >= hue_min_deg && h <= hue_max_deg) : (h >= hue_min_deg || h <= hue_max_deg);
}

std::vector<ColourClass> default_peg_ring_colours() {
  return {{"red", 340, 20, 0.4, 0.2},
          {"yellow", 40, 70, 0.4, 0.2},
          {"green", 90, 160, 0.4, 0.2},
          {"blue", 200, 260, 0.4, 0.2}};
}

std::string PegRingOptions::validate() const {
  auto positive = [](const char* name, double v) -> std::string {
    if (!(v > 0)) return std::string(name) + " = " + std::to_string(v) + " must be > 0";
    return {};
  };
  if (colours.empty()) return std::string("colours is empty: at least one colour class is needed");
  for (const ColourClass& c : colours) {
    if (c.hue_min_deg < 0 || c.hue_min_deg > 360 || c.hue_max_deg < 0 || c.hue_max_deg > 360)
      return "colour '" + c.name + "': hue bounds must lie in [0, 360]";
  }
  if (!(voxel_m >= 0)) return "voxel_m = " + std::to_string(voxel_m) + " must be >= 0";
  for (const auto& [name, v] : {std::pair<const char*, double>{"cluster_tolerance_m", cluster_tolerance_m},
                                {"ring_distance_m", ring_distance_m},
                                {"peg_distance_m", peg_distance_m},
                                {"normal_radius_m", normal_radius_m},
                                {"ring_radius_min_m", ring_radius_min_m},
                                {"peg_radius_min_m", peg_radius_min_m}}) {
    if (std::string p = positive(name, v); !p.empty()) return p;
  }
  if (ring_radius_max_m <= ring_radius_min_m)
    return "ring_radius_max_m = " + std::to_string(ring_radius_max_m) + " must exceed ring_radius_min_m";
  if (peg_radius_max_m <= peg_radius_min_m)
    return "peg_radius_max_m = " + std::to_string(peg_radius_max_m) + " must exceed peg_radius_min_m";
  if (min_cluster_points < 3) return "min_cluster_points = " + std::to_string(min_cluster_points) + " must be >= 3";
  if (!(min_inlier_fraction > 0 && min_inlier_fraction <= 1))
    return "min_inlier_fraction = " + std::to_string(min_inlier_fraction) + " must lie in (0, 1]";
  if (ransac_iterations < 1) return "ransac_iterations = " + std::to_string(ransac_iterations) + " must be >= 1";
  return {};
}

double axis_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = std::min(1.0, std::abs(a.normalized().dot(b.normalized())));
  return std::acos(c) * 180.0 / M_PI;
}

namespace {

/// Whether most of the cluster lies on one of the known pegs.
bool on_known_peg(const CloudRGB& cluster, const std::vector<PegRingObject>& pegs, const PegRingOptions& o) {
  for (const PegRingObject& peg : pegs) {
    if (peg.kind != PegRingObject::Kind::kPeg) continue;
    std::size_t near = 0;
    for (const auto& q : cluster.points) {
      const Eigen::Vector3d d = Eigen::Vector3d(q.x, q.y, q.z) - peg.centre;
      const double along = d.dot(peg.axis);
      const double across = (d - along * peg.axis).norm();
      if (std::abs(along) <= 0.5 * peg.length + o.peg_distance_m && across <= peg.radius + 2 * o.peg_distance_m) ++near;
    }
    if (2 * near >= cluster.size()) return true;
  }
  return false;
}

}  // namespace

std::vector<PegRingObject> detect_pegs_rings(const CloudRGB& input, const PegRingOptions& o, bool rings, bool pegs,
                                             const std::vector<PegRingObject>& known_pegs) {
  if (const auto problem = o.validate(); !problem.empty()) throw std::invalid_argument(problem);
  std::vector<PegRingObject> found;
  if (input.empty() || (!rings && !pegs)) return found;

  // Colour first, then subsample each colour on its own: a voxel never
  // averages a ring's colour with the board's.
  for (const ColourClass& colour : o.colours) {
    auto selected = std::make_shared<CloudRGB>();
    for (const auto& p : input.points) {
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && colour.contains(p)) selected->push_back(p);
    }
    if (static_cast<int>(selected->size()) < o.min_cluster_points) continue;
    auto sub = selected;
    if (o.voxel_m > 0) {
      sub = std::make_shared<CloudRGB>();
      pcl::VoxelGrid<pcl::PointXYZRGB> grid;
      grid.setInputCloud(selected);
      grid.setLeafSize(static_cast<float>(o.voxel_m), static_cast<float>(o.voxel_m), static_cast<float>(o.voxel_m));
      grid.filter(*sub);
    }
    auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZRGB>>();
    tree->setInputCloud(sub);
    std::vector<pcl::PointIndices> clusters;
    pcl::EuclideanClusterExtraction<pcl::PointXYZRGB> ec;
    ec.setClusterTolerance(o.cluster_tolerance_m);
    ec.setMinClusterSize(o.min_cluster_points);
    ec.setMaxClusterSize(std::numeric_limits<int>::max());
    ec.setSearchMethod(tree);
    ec.setInputCloud(sub);
    ec.extract(clusters);

    std::vector<PegRingObject> of_colour;
    for (const pcl::PointIndices& idx : clusters) {
      auto cluster = std::make_shared<CloudRGB>(*sub, idx.indices);
      if (!known_pegs.empty() && on_known_peg(*cluster, known_pegs, o)) continue;
      const double n = static_cast<double>(cluster->size());
      const Fit circle = rings ? fit_circle(cluster, o) : Fit{};
      const Fit cylinder = pegs ? fit_cylinder(cluster, o) : Fit{};
      const double fc = circle.ok ? circle.inliers.indices.size() / n : 0.0;
      const double fy = cylinder.ok ? cylinder.inliers.indices.size() / n : 0.0;
      if (std::max(fc, fy) < o.min_inlier_fraction) continue;
      PegRingObject obj;
      obj.colour = colour.name;
      obj.points = static_cast<int>(cluster->size());
      obj.cluster = cluster;
      if (fc >= fy) {
        const auto& c = circle.coefficients.values;
        obj.kind = PegRingObject::Kind::kRing;
        obj.centre = Eigen::Vector3d(c[0], c[1], c[2]);
        obj.radius = c[3];
        obj.axis = Eigen::Vector3d(c[4], c[5], c[6]).normalized();
        obj.inliers = static_cast<int>(circle.inliers.indices.size());
        if (o.refine_torus && circle.inliers.indices.size() >= 7) {
          // The whole cluster, not just the circle's inliers: when RANSAC's
          // circle is off, its inliers are a biased part of the ring.
          std::vector<Eigen::Vector3d> pts;
          for (const auto& q : cluster->points) pts.emplace_back(q.x, q.y, q.z);
          Torus start;
          start.centre = obj.centre;
          start.axis = obj.axis;
          start.major_radius = obj.radius;
          const TorusFit t = fit_torus(pts, start);
          // Keep the refinement only when it stays a plausible ring.
          if (t.torus.major_radius >= o.ring_radius_min_m && t.torus.major_radius <= o.ring_radius_max_m &&
              t.torus.minor_radius > 0 && t.torus.minor_radius < t.torus.major_radius) {
            obj.centre = t.torus.centre;
            obj.axis = t.torus.axis;
            obj.radius = t.torus.major_radius;
            obj.tube_radius = t.torus.minor_radius;
          }
        }
      } else {
        const auto& c = cylinder.coefficients.values;
        obj.kind = PegRingObject::Kind::kPeg;
        const Eigen::Vector3d p0(c[0], c[1], c[2]);
        obj.axis = Eigen::Vector3d(c[3], c[4], c[5]).normalized();
        obj.radius = c[6];
        obj.inliers = static_cast<int>(cylinder.inliers.indices.size());
        // The peg's seen length: its inliers' extent along the axis.
        double lo = std::numeric_limits<double>::max(), hi = -lo;
        for (int i : cylinder.inliers.indices) {
          const auto& p = (*cluster)[static_cast<std::size_t>(i)];
          const double t = (Eigen::Vector3d(p.x, p.y, p.z) - p0).dot(obj.axis);
          lo = std::min(lo, t);
          hi = std::max(hi, t);
        }
        obj.centre = p0 + 0.5 * (lo + hi) * obj.axis;
        obj.length = hi - lo;
      }
      of_colour.push_back(std::move(obj));
    }
    std::stable_sort(of_colour.begin(), of_colour.end(), [](const PegRingObject& a, const PegRingObject& b) {
      if (a.kind != b.kind) return a.kind < b.kind;
      return a.points > b.points;
    });
    for (auto& obj : of_colour) found.push_back(std::move(obj));
  }
  return found;
}

}  // namespace mspipe::segmentation

// Surgical instruments: shafts (cylinders) entering through their own trocars,
// with a two-jaw tip, moving on deterministic trajectories above the tissue.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "scene.hpp"
#include "tool_texture.hpp"

namespace mspipe::synthetic {

/// Render geometry: a triangle soup with per-vertex normals and materials.
struct Geometry {
  enum Material : std::uint8_t { kTissue = 0, kShaft = 1, kJaw = 2, kCatheter = 3 };
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3f> normals;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<std::uint8_t> material;
  /// Realistic instruments only, one per vertex of theirs (shorter than
  /// `vertices` when other geometry follows): (s from the jaws' pivot in m,
  /// around the shaft 0-1; s < 0 on the jaws) and the instrument's index.
  std::vector<Eigen::Vector2f> uv;
  std::vector<std::uint8_t> part;
  void clear() {
    vertices.clear();
    normals.clear();
    triangles.clear();
    material.clear();
    uv.clear();
    part.clear();
  }
};

struct InstrumentPath {
  Eigen::Vector3d trocar;        ///< where the shaft enters (world)
  Eigen::Vector2d centre;        ///< mean tip position over the tissue (x, y)
  Eigen::Vector2d amplitude;     ///< tip oscillation (x, y)
  Eigen::Vector3d omega, phase;  ///< tip oscillation frequencies (rad/s) and phases: x, y, jaw
  double clearance_m;            ///< mean height of the tip above the tissue
};

/// Realistic instruments: their look (tool_texture.hpp) and paths that bring
/// them towards and away from the camera, some entering from their trocar.
struct RealisticToolOptions {
  bool enabled = true;                ///< false: the ideal scene's plain tools and paths
  double depth_amplitude_m = 0.012;   ///< tip motion along the shaft (in and out, towards and away from the camera)
  double height_amplitude_m = 0.022;  ///< tip rising towards the camera and back
  double entry_duration_s = 1.5;      ///< how long an entering instrument takes from out of view to its path
};

/// Appends one instrument: a shaft from `trocar` to the jaws' pivot and two
/// jaws of 11 mm ending at `tip`, opened by `opening` rad each.
void add_instrument(Geometry& out, const Eigen::Vector3d& trocar, const Eigen::Vector3d& tip, double opening);

class Instruments {
 public:
  /// `clearance_m`: the lowest mean height of a tip above the tissue; each
  /// instrument's mean height is drawn in [clearance_m, clearance_m + 6 mm].
  /// Higher tips are nearer the endoscope and cover more of its view.
  /// `spread` scales the tips' mean distance from the midline (x = 0), where
  /// the endoscope looks: below 1 the instruments work nearer the view's centre.
  Instruments(int count, std::uint64_t seed, const Scene& scene, double clearance_m = 0.008, double spread = 1.0);
  /// Realistic instruments working around `view_centre` (world x, y: where
  /// the endoscope looks), alternately from the left and the right trocars;
  /// odd ones enter the view from their trocar after the first frame.
  Instruments(int count, std::uint64_t seed, const Scene& scene, double clearance_m, double spread,
              const RealisticToolOptions& realistic, const Eigen::Vector2d& view_centre);
  bool realistic() const { return realistic_.enabled; }
  ToolStyle style(int i) const { return styles_[static_cast<std::size_t>(i)]; }
  double radius(int i) const { return style(i) == ToolStyle::kRobotic ? kShaftRadius : 0.0025; }
  const ToolTexture& texture() const { return texture_; }
  int count() const { return static_cast<int>(paths_.size()); }
  /// The tip position of instrument i at time t (world).
  Eigen::Vector3d tip(int i, double t) const;
  const InstrumentPath& path(int i) const { return paths_[static_cast<std::size_t>(i)]; }
  /// Appends every instrument's surface at time t (world frame).
  void build(double t, Geometry& out) const;

  static constexpr double kShaftRadius = 0.004;  ///< 8 mm instruments

 private:
  const Scene* scene_;
  std::vector<InstrumentPath> paths_;
  RealisticToolOptions realistic_;  ///< enabled only by the realistic constructor
  std::vector<ToolStyle> styles_;
  std::vector<double> entry_s_;  ///< time an entering instrument starts in (< 0: in view from the start)
  ToolTexture texture_;
};

}  // namespace mspipe::synthetic

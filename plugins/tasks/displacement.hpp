// A seeded rigid displacement of a model: the unknown pose of a pre-operative
// model relative to the robot's world in a synthetic experiment. The model
// keeps its own vertical (a CT/MRI's axes are known: the patient lies supine),
// so the default displacement is a turn about `up` plus a shift; a tilt away
// from `up` can be added, but then "highest along up" picks another vertex.
#pragma once

#include <cstdint>

#include <Eigen/Geometry>

#include "mspipe/payloads/mesh.hpp"

namespace mspipe::tasks {

struct DisplacementOptions {
  std::uint64_t seed = 1;
  double max_yaw_deg = 180.0;      ///< turn about `up`, uniform in [-max, max]
  double max_tilt_deg = 0.0;       ///< turn about a random axis normal to `up`, uniform in [-max, max]
  double min_translation_m = 0.0;  ///< shift in a uniformly random direction, length uniform in [min, max]
  double max_translation_m = 0.03;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();

  /// Empty when valid, else the field, the value and the bound.
  std::string validate() const;
};

/// The displacement T_model_world (metres): a point p of the world lies at
/// T * p in the model frame. The same options give the same transform.
Eigen::Isometry3d seeded_displacement(const DisplacementOptions& options);

/// The mesh moved by T (metres; converted to the mesh's unit), normals
/// rotated, labels and colours kept, `frame` renamed.
TriangleMesh displace_mesh(const TriangleMesh& mesh, const Eigen::Isometry3d& T, const std::string& frame);

/// The mesh with its vertices converted to `unit` ("m" or "mm"). A transform
/// in one unit applied to a mesh in another (registration.apply does not
/// convert) puts the model metres away from where it belongs.
TriangleMesh mesh_in_unit(TriangleMesh mesh, const std::string& unit);

}  // namespace mspipe::tasks

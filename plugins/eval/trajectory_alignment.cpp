#include "trajectory_alignment.hpp"

#include <Eigen/Geometry>

namespace mspipe::eval {

const char* to_string(Alignment alignment) {
  switch (alignment) {
    case Alignment::kNone:
      return "none";
    case Alignment::kSE3:
      return "se3";
    case Alignment::kSim3:
      return "sim3";
  }
  return "?";
}

std::optional<Alignment> parse_alignment(std::string_view name) {
  if (name == "none") return Alignment::kNone;
  if (name == "se3") return Alignment::kSE3;
  if (name == "sim3") return Alignment::kSim3;
  return std::nullopt;
}

Eigen::Isometry3d Similarity3::apply(const Eigen::Isometry3d& pose) const {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = rotation * pose.linear();
  out.translation() = apply(Eigen::Vector3d(pose.translation()));
  return out;
}

Similarity3 align_positions(const Eigen::Matrix3Xd& model, const Eigen::Matrix3Xd& data, Alignment alignment) {
  Similarity3 s;
  if (alignment == Alignment::kNone || model.cols() == 0) return s;
  const Eigen::Matrix4d T = Eigen::umeyama(model, data, alignment == Alignment::kSim3);
  // umeyama returns [c R, t; 0 1]: c is the norm of any column of the 3x3 block.
  const Eigen::Matrix3d cR = T.topLeftCorner<3, 3>();
  s.scale = alignment == Alignment::kSim3 ? cR.col(0).norm() : 1.0;
  s.rotation = cR / s.scale;
  s.translation = T.topRightCorner<3, 1>();
  return s;
}

}  // namespace mspipe::eval

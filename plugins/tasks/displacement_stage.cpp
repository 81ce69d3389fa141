// tasks.displace_model: the pre-operative model at an unknown (seeded) pose,
// with the true pose for the target errors (stage adapter over displacement.hpp).
#include <cmath>

#include "displacement.hpp"
#include "mspipe/payloads/mesh.hpp"
#include "mspipe/payloads/transform.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe::tasks {
namespace {

class DisplaceModelStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("tasks.displace_model", "A model moved by a seeded rigid displacement, with its true pose")
        .description(
            "Moves each mesh (e.g. the synthetic scene's world-frame model) into a model frame by a seeded "
            "displacement T_model_world: a turn about `up` (uniform in +-max_yaw_deg), an optional tilt about a "
            "random horizontal axis (+-max_tilt_deg; it changes which vertex is highest along up) and a shift of "
            "uniform length in [min_translation_mm, max_translation_mm] in a uniform direction. Emits the moved "
            "mesh and the true T_world_model (the inverse, translation in `unit`) for tasks.targets.groundtruth and "
            "eval.registration. Metrics: yaw_deg, tilt_deg, translation_mm, rotation_deg.")
        .input<TriangleMesh>("mesh", "the model in the world")
        .output<TriangleMesh>("mesh", "the model in its own frame, in `unit` (labels kept)")
        .output<Transform>("groundtruth", "the true T_world_model")
        .param(ParamSpec::integer("seed", 1).min(0).help("of the displacement"))
        .param(ParamSpec::real("max_yaw_deg", 180).range(0, 180).unit("deg").help("turn about up"))
        .param(ParamSpec::real("max_tilt_deg", 0).range(0, 90).unit("deg").help("turn about a horizontal axis"))
        .param(ParamSpec::real("min_translation_mm", 0).min(0).unit("mm").help("shortest shift"))
        .param(ParamSpec::real("max_translation_mm", 30).min(0).unit("mm").help("longest shift"))
        .param(ParamSpec::reals("up", {0, 0, 1}).length(3, 3).help("the world's (and the model's) vertical"))
        .param(ParamSpec::text("frame", "model").help("frame name of the moved mesh"))
        .param(ParamSpec::text("unit", "mm")
                   .one_of({"m", "mm"})
                   .help("unit of the ground-truth translation and of the moved mesh"));
  }

  void configure(const Params& p) override {
    o_.seed = static_cast<std::uint64_t>(p.integer("seed"));
    o_.max_yaw_deg = p.real("max_yaw_deg");
    o_.max_tilt_deg = p.real("max_tilt_deg");
    o_.min_translation_m = p.real("min_translation_mm") * 1e-3;
    o_.max_translation_m = p.real("max_translation_mm") * 1e-3;
    const auto& u = p.reals("up");
    o_.up = Eigen::Vector3d(u[0], u[1], u[2]);
    if (const std::string e = o_.validate(); !e.empty()) throw ConfigError(e);
    frame_ = p.text("frame");
    unit_ = p.text("unit");
    unit_per_m_ = unit_ == "mm" ? 1e3 : 1.0;
    T_model_world_ = seeded_displacement(o_);
    const Eigen::Vector3d up = o_.up.normalized();
    const Eigen::Matrix3d& R = T_model_world_.linear();
    // The yaw is the turn of a horizontal vector about up; the tilt the angle between up and R up.
    const Eigen::Vector3d h = up.unitOrthogonal();
    const Eigen::Vector3d Rh = R * h - (R * h).dot(up) * up;
    context().metric("yaw_deg", std::atan2(h.cross(Rh).dot(up), h.dot(Rh)) * 180.0 / M_PI);
    context().metric("tilt_deg", std::acos(std::min(1.0, (R * up).dot(up))) * 180.0 / M_PI);
    context().metric("rotation_deg", Eigen::AngleAxisd(R).angle() * 180.0 / M_PI);
    context().metric("translation_mm", T_model_world_.translation().norm() * 1e3);
  }

  Flow process(const Inputs& in, Outputs& out) override {
    const auto mesh = in.get<TriangleMesh>("mesh");
    const double t = in.timestamp("mesh");
    Transform gt;
    gt.T_to_from = T_model_world_.inverse();
    gt.T_to_from.translation() *= unit_per_m_;
    gt.from_frame = frame_;
    gt.to_frame = mesh->frame.empty() ? "world" : mesh->frame;
    // The mesh in the ground truth's unit: the registration's transforms (mm here) are applied to it as is.
    out.emit("mesh", mesh_in_unit(displace_mesh(*mesh, T_model_world_, frame_), unit_), t);
    out.emit("groundtruth", gt, t);
    return Flow::kContinue;
  }

 private:
  DisplacementOptions o_;
  std::string frame_;
  std::string unit_ = "mm";
  double unit_per_m_ = 1e3;
  Eigen::Isometry3d T_model_world_ = Eigen::Isometry3d::Identity();
};

}  // namespace
}  // namespace mspipe::tasks

MSPIPE_STAGE(mspipe::tasks::DisplaceModelStage)

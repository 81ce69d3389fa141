#include "mspipe/payloads/frame.hpp"
#include "mspipe/plugin.hpp"
#include "tof_stereo_fusion.hpp"

namespace mspipe::sensors {
namespace {

class TofStereoFusion : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("sensors.tof_stereo_fusion",
                     "ToF depth coloured from a stereo pair, each point from a camera that sees it")
        .description(
            "Inputs are zipped frame by frame. The ToF frame carries its depth (CV_32F metres) and camera model; "
            "its T_left_right is taken as the ToF's pose in the left colour camera unless tof_to_left is given. "
            "The stereo frame must be rectified or distortion-free; the extrinsics are those of the cameras as "
            "they arrive here (after rectification, the rectified left camera's).")
        .input<Frame>("tof", "ToF depth frames")
        .input<Frame>("stereo", "colour stereo frames (image, right, camera models, T_left_right)")
        .output<PointCloud>("cloud", "coloured points in the left camera's frame")
        .param(ParamSpec::reals("tof_to_left", {})
                   .help("ToF pose in the left camera: x y z roll pitch yaw (m, deg) or 16 numbers; [] to use the ToF "
                         "frame's"))
        .param(ParamSpec::real("visibility_tolerance_m", 0.005).greater_than(0).unit("m").help("z-buffer tolerance"))
        .param(ParamSpec::integer("splat_radius_px", 1).range(0, 10).unit("px").help("z-buffer footprint of a point"))
        .param(ParamSpec::flag("keep_uncoloured", false).help("keep points neither camera sees (grey)"));
  }
  void configure(const Params& p) override {
    if (!p.reals("tof_to_left").empty()) T_left_tof_ = transform_from_numbers(p.reals("tof_to_left"));
    options_.visibility_tolerance_m = p.real("visibility_tolerance_m");
    options_.splat_radius_px = static_cast<int>(p.integer("splat_radius_px"));
    options_.keep_uncoloured = p.flag("keep_uncoloured");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto tof = in.get<Frame>("tof");
    const auto stereo = in.get<Frame>("stereo");
    if (stereo->right.empty()) throw DataError(stereo->source, "the stereo input has no right image");
    ColourCamera left, right;
    left.image = stereo->image;
    left.model = stereo->camera;
    left.T_camera_tof = T_left_tof_.value_or(tof->T_left_right);
    right.image = stereo->right;
    right.model = stereo->camera_right;
    right.T_camera_tof = stereo->T_left_right.inverse() * left.T_camera_tof;
    FusionStats s;
    PointCloud cloud = fuse_tof_stereo(tof->depth, tof->camera, left, right, options_, &s);
    cloud.timestamp = tof->timestamp;
    total_ += s.points;
    from_right_ += s.from_right;
    from_left_ += s.from_left;
    out.emit("cloud", std::move(cloud), tof->timestamp);
    return Flow::kContinue;
  }
  void finish(Outputs&) override {
    context().metric("points", static_cast<double>(total_));
    context().metric("only_left_fraction", total_ ? static_cast<double>(from_left_) / total_ : 0.0);
    context().metric("only_right_fraction", total_ ? static_cast<double>(from_right_) / total_ : 0.0);
  }

 private:
  std::optional<Eigen::Isometry3d> T_left_tof_;
  FusionOptions options_;
  std::size_t total_ = 0, from_left_ = 0, from_right_ = 0;
};

}  // namespace
}  // namespace mspipe::sensors

MSPIPE_STAGE(mspipe::sensors::TofStereoFusion)

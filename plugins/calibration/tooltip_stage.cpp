// calibration.tooltip: the stage adapter over calibrate_tooltip() (tooltip_calibration.hpp).
#include <cmath>
#include <string>
#include <vector>

#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/transform.hpp"
#include "mspipe/plugin.hpp"
#include "tooltip_calibration.hpp"

namespace mspipe::calibration {
namespace {

class TooltipStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("calibration.tooltip", "ToF tool-tip estimation from a flat target at known distances")
        .description(
            "Thesis section 2.9.1 / Table 2.5. Each ToF frame (depth CV_32F metres, its camera model) sees a flat "
            "target perpendicular to the endoscope axis at the known distance distances_mm[i] from the tip (frames "
            "in that order). RANSAC plane per frame; the offset is mean(measured - known), the first-order fit "
            "measured = slope known + intercept, the orientation the mean latitude rho and longitude theta (rad). "
            "Emits T_tof_tip (mm) at end of stream; metrics offset_mm, slope, intercept_mm, rho_rad, theta_rad, "
            "fit_rms_mm, and per view measured_<i>_mm and plane_rms_<i>_mm.")
        .input<Frame>("tof", "ToF depth frames, one per known distance")
        .output<Transform>("tip", "T_tof_tip: the tool tip in the ToF frame (mm)")
        .param(ParamSpec::reals("distances_mm", {}).min(0).unit("mm").help("known target distances, one per frame"))
        .param(ParamSpec::real("ransac_threshold_mm", 1.5).greater_than(0).unit("mm").help("RANSAC inlier distance"))
        .param(ParamSpec::integer("ransac_iterations", 300).min(1).help("RANSAC iterations"))
        .param(ParamSpec::integer("stride", 2).range(1, 64).unit("px").help("use every stride-th pixel"))
        .param(ParamSpec::integer("seed", 1).min(0).help("RANSAC seed"));
  }

  void configure(const Params& p) override {
    distances_ = p.reals("distances_mm");
    if (distances_.size() < 2) throw ConfigError("distances_mm: at least 2 known distances are needed");
    ransac_.threshold = p.real("ransac_threshold_mm");
    ransac_.iterations = static_cast<int>(p.integer("ransac_iterations"));
    ransac_.seed = static_cast<std::uint64_t>(p.integer("seed"));
    stride_ = static_cast<int>(p.integer("stride"));
  }

  Flow process(const Inputs& in, Outputs&) override {
    const auto f = in.get<Frame>("tof");
    if (f->depth.empty() && f->image.type() != CV_32FC1) throw DataError(f->source, "no CV_32F depth in the frame");
    const cv::Mat depth = f->depth.empty() ? f->image : f->depth;
    if (depth.type() != CV_32FC1) throw DataError(f->source, "ToF depth must be CV_32FC1 metres");
    if (!f->camera.valid()) throw DataError(f->source, "the ToF frame has no valid camera model");
    if (views_.size() >= distances_.size()) {
      context().warn(f->source + ": more frames than distances_mm; ignored");
      return Flow::kContinue;
    }
    PlaneView v;
    v.true_distance = distances_[views_.size()];
    for (int r = 0; r < depth.rows; r += stride_)
      for (int c = 0; c < depth.cols; c += stride_) {
        const float z = depth.at<float>(r, c);
        if (std::isfinite(z) && z > 0) v.points.push_back(f->camera.unproject(c, r, 1000.0 * z));
      }
    views_.push_back(std::move(v));
    sources_.push_back(f->source);
    return Flow::kContinue;
  }

  void finish(Outputs& out) override {
    auto& ctx = context();
    if (views_.size() < distances_.size())
      throw DataError(
          views_.empty() ? "input 'tof'" : sources_.back(),
          std::to_string(views_.size()) + " frames for " + std::to_string(distances_.size()) + " known distances");
    TooltipCalibration r;
    try {
      r = calibrate_tooltip(views_, ransac_);
    } catch (const std::invalid_argument& e) {
      throw DataError("input 'tof'", e.what());
    }
    ctx.metric("offset_mm", r.offset);
    ctx.metric("slope", r.slope);
    ctx.metric("intercept_mm", r.intercept);
    ctx.metric("rho_rad", r.rho);
    ctx.metric("theta_rad", r.theta);
    ctx.metric("fit_rms_mm", r.fit_rms);
    for (std::size_t i = 0; i < r.views.size(); ++i) {
      ctx.metric("measured_" + std::to_string(i) + "_mm", r.views[i].measured_distance);
      ctx.metric("plane_rms_" + std::to_string(i) + "_mm", r.views[i].plane.rms);
    }
    Transform T;
    T.T_to_from = r.T_tof_tip;
    T.from_frame = "tool_tip";
    T.to_frame = "tof";
    T.rmse = r.fit_rms;
    out.emit("tip", std::move(T), 0.0);
  }

 private:
  std::vector<double> distances_;
  RansacOptions ransac_;
  int stride_ = 2;
  std::vector<PlaneView> views_;
  std::vector<std::string> sources_;
};

}  // namespace
}  // namespace mspipe::calibration

MSPIPE_STAGE(mspipe::calibration::TooltipStage)

// eval.trajectory: the stage adapter over evaluate_trajectory() (trajectory_metrics.hpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "mspipe/artifact.hpp"
#include "mspipe/io/tum.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/plugin.hpp"
#include "trajectory_metrics.hpp"
#include "trajectory_plot.hpp"

namespace mspipe::eval {
namespace {

std::string format_number(double value) {
  std::ostringstream ss;
  ss << value;
  return ss.str();
}

class TrajectoryStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("eval.trajectory", "ATE and RPE of an estimated trajectory against ground truth (TUM conventions)")
        .description(
            "Associates estimate and ground truth by timestamp (|dt| < max_difference_s, greedy, TUM's "
            "associate.py), aligns the estimate (none, se3: rigid, sim3: with scale, for monocular), and reports "
            "<node>.ate_rmse_m, .ate_mean_m, .ate_median_m, .ate_max_m, .ate_zero_motion_m (an estimate that never "
            "moves, on the same frames; se3/sim3), .rpe_trans_rmse_m, .rpe_rot_rmse_deg, "
            ".scale, .matched, .tracked_fraction, .alignment, .groundtruth_length_m (path length of the matched "
            "ground truth) and .ate_percent_of_length. Each trajectory comes from its input when "
            "connected, else from its file. Writes the aligned estimate (TUM) and a plot (PNG). Computed at end "
            "of stream. With fail_above set, an ATE RMSE above it fails the run's quality gate (exit 3). An "
            "estimate from an input with fewer than 3 poses (a SLAM that never initialised) reports "
            ".estimate_poses, .matched and .tracked_fraction (and .stream_poses, .untracked_poses for a pose "
            "stream) and fails the gate (a warning without fail_above); an estimate file that does not match the "
            "ground truth is a data error.")
        .input<Trajectory>("estimate", "estimated trajectory", kPortLatched | kPortOptional)
        .input<CameraPose>("poses", "estimated poses as a stream (valid=false: not tracked)", kPortOptional)
        .input<Trajectory>("groundtruth", "ground-truth trajectory", kPortLatched | kPortOptional)
        .input<CameraPose>("groundtruth_poses", "ground truth as a stream (e.g. a simulator's), zipped with 'poses'",
                           kPortOptional)
        .param(ParamSpec::path("estimate_file").optional().help("TUM estimate, when no estimate input is connected"))
        .param(ParamSpec::path("groundtruth_file").optional().help("TUM ground truth, when its input is unconnected"))
        .param(ParamSpec::text("alignment", "se3")
                   .one_of({"none", "se3", "sim3"})
                   .help("none; se3: rigid (stereo, RGB-D); sim3: rigid with scale (monocular)"))
        .param(ParamSpec::real("max_difference_s", 0.02)
                   .greater_than(0)
                   .max(10)
                   .unit("s")
                   .help("association tolerance: |t_est - t_gt| below it"))
        .param(ParamSpec::real("rpe_delta", 1.0).greater_than(0).help("RPE delta, in rpe_unit"))
        .param(ParamSpec::text("rpe_unit", "seconds").one_of({"frames", "seconds"}).help("unit of rpe_delta"))
        .param(ParamSpec::real("fail_above")
                   .optional()
                   .min(0)
                   .unit("m")
                   .help("quality gate: fail when the ATE RMSE exceeds this"))
        .param(ParamSpec::real("view_returns_at_s", -1)
                   .help("when the view came back after an interruption (s; < 0: none): adds "
                         ".posed_after_return, .frames_to_pose_after_return, .seconds_to_pose_after_return"))
        .param(ParamSpec::artifact("aligned_file", "aligned.tum").help("artifact: the aligned estimate (TUM)"))
        .param(ParamSpec::artifact("plot_file", "trajectory.png").help("artifact: top view and ATE over time (PNG)"));
  }

  void configure(const Params& p) override {
    if (p.has("estimate_file")) estimate_file_ = p.path("estimate_file");
    if (p.has("groundtruth_file")) groundtruth_file_ = p.path("groundtruth_file");
    options_.alignment = *parse_alignment(p.text("alignment"));
    options_.max_difference_s = p.real("max_difference_s");
    options_.rpe_delta = p.real("rpe_delta");
    options_.rpe_unit = p.text("rpe_unit") == "frames" ? DeltaUnit::kFrames : DeltaUnit::kSeconds;
    if (const auto problem = options_.validate(); !problem.empty()) throw ConfigError(problem);
    if (p.has("fail_above")) fail_above_ = p.real("fail_above");
    view_returns_at_s_ = p.real("view_returns_at_s");
    aligned_file_ = p.text("aligned_file");
    plot_file_ = p.text("plot_file");
  }

  Flow process(const Inputs& in, Outputs&) override {
    if (auto estimate = in.get<Trajectory>("estimate")) estimate_ = std::move(estimate);
    if (auto groundtruth = in.get<Trajectory>("groundtruth")) groundtruth_ = std::move(groundtruth);
    if (auto g = in.get<CameraPose>("groundtruth_poses"))
      streamed_groundtruth_.poses.push_back({g->timestamp, g->T_world_camera});
    if (auto pose = in.get<CameraPose>("poses")) {
      span_begin_ = std::min(span_begin_, pose->timestamp);
      span_end_ = std::max(span_end_, pose->timestamp);
      ++stream_poses_;
      if (pose->valid) streamed_.poses.push_back({pose->timestamp, pose->T_world_camera});
    }
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    auto& ctx = context();
    // Where each trajectory comes from: its input, else its file.
    std::string estimate_name, groundtruth_name;
    std::optional<EstimateSpan> span;
    Trajectory estimate;
    if (estimate_) {
      estimate = *estimate_;
      estimate_name = "input 'estimate'";
    } else if (stream_poses_ > 0) {
      std::stable_sort(streamed_.poses.begin(), streamed_.poses.end(),
                       [](const StampedPose& a, const StampedPose& b) { return a.timestamp < b.timestamp; });
      estimate = std::move(streamed_);
      span = EstimateSpan{span_begin_, span_end_};
      estimate_name = "input 'poses'";
    } else if (!estimate_file_.empty()) {
      estimate = read_tum_trajectory(estimate_file_);
      estimate_name = estimate_file_;
    } else {
      // Most often the input is connected and its stream ended empty (frames=0): no data, not a bad pipeline.
      throw DataError("node '" + ctx.node_name() + "'",
                      "no estimate: nothing arrived on 'estimate' or 'poses' (an empty stream: frames=0, or a "
                      "source without data?) and estimate_file is not set");
    }
    Trajectory groundtruth;
    if (groundtruth_) {
      groundtruth = *groundtruth_;
      groundtruth_name = "input 'groundtruth'";
    } else if (!streamed_groundtruth_.poses.empty()) {
      groundtruth = streamed_groundtruth_;
      groundtruth_name = "input 'groundtruth_poses'";
    } else if (!groundtruth_file_.empty()) {
      groundtruth = read_tum_trajectory(groundtruth_file_);
      groundtruth_name = groundtruth_file_;
    } else {
      throw ConfigError("node '" + ctx.node_name() +
                        "': no ground truth: connect the 'groundtruth' input, or set groundtruth_file");
    }

    if (view_returns_at_s_ >= 0.0) {
      const ViewReturn v = view_return(groundtruth, estimate, view_returns_at_s_, options_.max_difference_s);
      ctx.metric("frames_after_return", static_cast<double>(v.frames));
      ctx.metric("posed_after_return", v.posed_fraction());
      ctx.metric("frames_to_pose_after_return", static_cast<double>(v.frames_to_pose));
      ctx.metric("seconds_to_pose_after_return", v.seconds_to_pose);
    }
    TrajectoryEvaluation r;
    try {
      r = evaluate_trajectory(groundtruth, estimate, options_, span);
    } catch (const TooFewMatches& e) {
      if ((estimate_ || span) && estimate.poses.size() < kMinMatches) {
        // An estimate from another node with almost no pose: the estimator
        // failed on this data (a SLAM that never initialised), a result, not
        // malformed input: report it, and fail the gate if any. Many poses
        // matching none stay a data error (clocks or sequences that differ).
        report_untracked(estimate.poses.size(), groundtruth.poses.size(), e.matched());
        return;
      }
      throw DataError(estimate_name, "only " + std::to_string(e.matched()) + " of its " +
                                         std::to_string(estimate.poses.size()) + " poses match ground truth " +
                                         groundtruth_name +
                                         " within max_difference_s = " + format_number(options_.max_difference_s) +
                                         " s (at least " + std::to_string(kMinMatches) + " needed)");
    }
    if (stream_poses_ > 0 && !estimate_) {
      ctx.metric("stream_poses", static_cast<double>(stream_poses_));
      ctx.metric("untracked_poses", static_cast<double>(stream_poses_ - estimate.poses.size()));
    }

    ctx.metric("alignment", std::string(to_string(r.alignment)));
    ctx.metric("ate_rmse_m", r.ate.rmse);
    ctx.metric("ate_mean_m", r.ate.mean);
    ctx.metric("ate_median_m", r.ate.median);
    ctx.metric("ate_max_m", r.ate.max);
    // What an estimate that never moves scores on the same frames: an ATE above it is worse than standing still.
    if (r.alignment != Alignment::kNone) ctx.metric("ate_zero_motion_m", zero_motion_ate_rmse(r.matched_groundtruth));
    if (r.rpe_translation.count > 0) {
      ctx.metric("rpe_trans_rmse_m", r.rpe_translation.rmse);
      ctx.metric("rpe_rot_rmse_deg", r.rpe_rotation_deg.rmse);
    } else {
      ctx.warn("no RPE pair: the trajectory is shorter than rpe_delta = " + format_number(options_.rpe_delta) + " " +
               to_string(options_.rpe_unit));
    }
    ctx.metric("rpe_pairs", static_cast<double>(r.rpe_translation.count));
    // The path length of the matched ground truth: SLAM accuracy targets are
    // stated relative to it (ATE under x % of the distance travelled).
    double length = 0.0;
    for (std::size_t i = 1; i < r.matched_groundtruth.poses.size(); ++i)
      length += (r.matched_groundtruth.poses[i].T_world_camera.translation() -
                 r.matched_groundtruth.poses[i - 1].T_world_camera.translation())
                    .norm();
    ctx.metric("groundtruth_length_m", length);
    if (length > 0) ctx.metric("ate_percent_of_length", 100.0 * r.ate.rmse / length);
    ctx.metric("scale", r.scale);
    ctx.metric("matched", static_cast<double>(r.matched));
    // A pose stream knows how many frames there were: then the fraction is
    // frames tracked (and matched to ground truth) over all frames, the usual
    // SLAM figure; a trajectory file only allows the ground-truth-based one.
    ctx.metric("tracked_fraction", stream_poses_ > 0 && !estimate_
                                       ? static_cast<double>(r.matched) / static_cast<double>(stream_poses_)
                                       : r.tracked_fraction);
    if (options_.alignment == Alignment::kNone && estimate.keyframes_only)
      ctx.warn("alignment none on a keyframe trajectory: monocular estimates need sim3");

    write_tum_trajectory(ctx.artifact_path(aligned_file_), r.aligned_estimate);
    TrajectoryPlotOptions plot;
    plot.title = std::filesystem::path(estimate_name).filename().string();
    const cv::Mat img = render_trajectory_plot(r, plot);
    AtomicPath png(ctx.artifact_path(plot_file_));
    if (!cv::imwrite(png.temp_path().string(), img)) throw Error("cannot write the plot " + plot_file_);
    png.commit();

    char summary[200];
    std::snprintf(summary, sizeof summary, "ATE rmse %.4f m (%s, %zu pairs, scale %.4f), RPE %.4f m / %.3f deg",
                  r.ate.rmse, to_string(r.alignment), r.matched, r.scale, r.rpe_translation.rmse,
                  r.rpe_rotation_deg.rmse);
    ctx.info(summary);
    if (fail_above_ && r.ate.rmse > *fail_above_)
      ctx.fail_quality_gate("ATE RMSE " + format_number(r.ate.rmse) + " m is above fail_above " +
                            format_number(*fail_above_) + " m");
  }

 private:
  // The metrics of an estimate too poorly tracked for an ATE: `valid` poses,
  // `matched` of them to the `groundtruth` poses.
  void report_untracked(std::size_t valid, std::size_t groundtruth, std::size_t matched) {
    auto& ctx = context();
    // What "tracked" is a fraction of: the streamed frames, else the ground-truth poses.
    const std::size_t frames = stream_poses_ > 0 && !estimate_ ? stream_poses_ : groundtruth;
    if (stream_poses_ > 0 && !estimate_) {  // the estimate is the stream's valid poses
      ctx.metric("stream_poses", static_cast<double>(stream_poses_));
      ctx.metric("untracked_poses", static_cast<double>(stream_poses_ - valid));
    }
    ctx.metric("estimate_poses", static_cast<double>(valid));
    ctx.metric("matched", static_cast<double>(matched));
    ctx.metric("tracked_fraction", frames > 0 ? static_cast<double>(matched) / static_cast<double>(frames) : 0.0);
    const std::string against = stream_poses_ > 0 && !estimate_ ? " streamed frames, " : " ground-truth poses, ";
    const std::string why = "no ATE: the estimate has " + std::to_string(valid) + " poses for " +
                            std::to_string(frames) + against + std::to_string(matched) +
                            " matching ground truth (at least " + std::to_string(kMinMatches) + " needed)";
    if (fail_above_)
      ctx.fail_quality_gate(why);
    else
      ctx.warn(why);
  }

  std::string estimate_file_, groundtruth_file_, aligned_file_, plot_file_;
  TrajectoryEvalOptions options_;
  std::optional<double> fail_above_;
  double view_returns_at_s_ = -1.0;
  std::shared_ptr<const Trajectory> estimate_, groundtruth_;
  Trajectory streamed_groundtruth_;
  Trajectory streamed_;
  std::size_t stream_poses_ = 0;
  double span_begin_ = std::numeric_limits<double>::infinity();
  double span_end_ = -std::numeric_limits<double>::infinity();
};

}  // namespace
}  // namespace mspipe::eval

MSPIPE_STAGE(mspipe::eval::TrajectoryStage)

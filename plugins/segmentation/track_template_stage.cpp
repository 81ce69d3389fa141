// segmentation.track_template: recognise an object by template matching and
// track it with Shi-Tomasi features and Lucas-Kanade flow (thesis Algorithm 1;
// adapter over template_tracker.hpp).
#include <cmath>
#include <memory>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/metrics.hpp"
#include "mspipe/plugin.hpp"
#include "stage_util.hpp"
#include "template_tracker.hpp"

namespace mspipe::segmentation {
namespace {

class TrackTemplateStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("segmentation.track_template",
                     "Template recognition, then Shi-Tomasi + Lucas-Kanade tracking with 3-D position from depth")
        .description(
            "Finds the template (an image file, or template_roi cut from the first frame) by matching "
            "(ccorr_normed: the thesis's eq. 4.1; ccoeff_normed: zero-mean NCC) when the best score reaches "
            "match_threshold, then follows Shi-Tomasi features inside its box with pyramidal Lucas-Kanade flow "
            "(forward-backward checked). The object is lost when fewer than min_features survive, its box leaves "
            "the image or the box's own score drops below keep_threshold; matching then searches every frame "
            "until it is found again. With depth, the box centre's median depth gives a 3-D position (camera "
            "frame, m) and its velocity. Per frame a Metrics item (tracked, detected, u, v, box_x, box_y, score, "
            "features, x, y, z, vx, vy, vz) and a line of track.csv; at the end tracked_fraction, detections, "
            "losses. A template larger than the frames is a data error.")
        .input<Frame>("frames", "BGR or grey frames (depth optional)")
        .output<Metrics>("track", "the track in each frame")
        .param(ParamSpec::path("template").optional().help("template image file"))
        .param(ParamSpec::integers("template_roi", {})
                   .help("[x, y, width, height] of the first frame as the template (when no template file)"))
        .param(ParamSpec::text("method", "ccorr_normed").one_of({"ccorr_normed", "ccoeff_normed"}).help("matching"))
        .param(ParamSpec::real("match_threshold", 0.95).range(-1, 1).help("score that counts as recognised"))
        .param(ParamSpec::real("keep_threshold", 0.85).range(-1, 1).help("box score below which it is lost"))
        .param(ParamSpec::integer("max_features", 60).min(1).help("Shi-Tomasi corners in the box"))
        .param(ParamSpec::integer("min_features", 8).min(1).help("fewer tracked features: lost"))
        .param(ParamSpec::integer("lk_window_px", 21).range(5, 101).unit("px").help("Lucas-Kanade window (odd)"))
        .param(ParamSpec::integer("lk_levels", 3).range(0, 8).help("pyramid levels"))
        .param(ParamSpec::real("max_flow_error_px", 1.0).greater_than(0).unit("px").help("forward-backward check"))
        .param(ParamSpec::integer("depth_window_px", 5).range(0, 100).unit("px").help("median depth half window"))
        .param(ParamSpec::artifact("track_file", "track.csv").help("artifact ('' for none)"));
  }

  void configure(const Params& p) override {
    o_.match_method = p.text("method") == "ccorr_normed" ? cv::TM_CCORR_NORMED : cv::TM_CCOEFF_NORMED;
    o_.match_threshold = p.real("match_threshold");
    o_.keep_threshold = p.real("keep_threshold");
    o_.max_features = static_cast<int>(p.integer("max_features"));
    o_.min_features = static_cast<int>(p.integer("min_features"));
    o_.lk_window_px = static_cast<int>(p.integer("lk_window_px"));
    o_.lk_levels = static_cast<int>(p.integer("lk_levels"));
    o_.max_flow_error_px = p.real("max_flow_error_px");
    o_.depth_window_px = static_cast<int>(p.integer("depth_window_px"));
    check_options(context(), o_);
    roi_ = p.integers("template_roi");
    if (p.has("template")) {
      if (!roi_.empty()) throw ConfigError("set either template or template_roi, not both");
      template_file_ = p.path("template");
      const cv::Mat t = cv::imread(template_file_, cv::IMREAD_COLOR);
      if (t.empty()) throw DataError(template_file_, "cannot read the template image");
      tracker_ = std::make_unique<TemplateTracker>(t, o_);
    } else if (roi_.size() != 4 || roi_[2] < 4 || roi_[3] < 4) {
      throw ConfigError(context().node_name() +
                        ": needs a template file or template_roi = [x, y, width, height] with width, height >= 4");
    }
    track_file_ = p.text("track_file");
    csv_ << "frame,timestamp,tracked,detected,u,v,box_x,box_y,box_w,box_h,score,features,x,y,z,vx,vy,vz\n";
  }

  Flow process(const Inputs& in, Outputs& out) override {
    const auto frame = in.get<Frame>("frames");
    const std::string name = frame_name(frame->source, frame->index);
    if (!tracker_) {
      const cv::Rect roi(static_cast<int>(roi_[0]), static_cast<int>(roi_[1]), static_cast<int>(roi_[2]),
                         static_cast<int>(roi_[3]));
      if ((roi & cv::Rect(0, 0, frame->image.cols, frame->image.rows)) != roi) {
        throw DataError(name, "template_roi [" + std::to_string(roi.x) + ", " + std::to_string(roi.y) + ", " +
                                  std::to_string(roi.width) + ", " + std::to_string(roi.height) +
                                  "] is not inside the " + std::to_string(frame->image.cols) + "x" +
                                  std::to_string(frame->image.rows) + " image");
      }
      tracker_ = std::make_unique<TemplateTracker>(frame->image(roi).clone(), o_);
    }
    TemplateTrack t;
    try {
      t = tracker_->update(frame->image, frame->depth, frame->camera, frame->timestamp);
    } catch (const std::invalid_argument& e) {
      throw DataError(template_file_.empty() ? name : template_file_, std::string(e.what()) + " (" + name + ")");
    }
    ++frames_;
    if (t.tracked) ++tracked_;
    Metrics m;
    m.timestamp = frame->timestamp;
    const double nan = std::nan("");
    auto v = [&](const char* key, double value) { m.values.emplace_back(key, value); };
    v("tracked", t.tracked);
    v("detected", t.detected);
    v("u", t.tracked ? t.centre.x : nan);
    v("v", t.tracked ? t.centre.y : nan);
    v("box_x", t.tracked ? t.box.x : nan);
    v("box_y", t.tracked ? t.box.y : nan);
    v("score", t.tracked ? t.score : nan);
    v("features", t.features);
    v("x", t.has_position ? t.position.x() : nan);
    v("y", t.has_position ? t.position.y() : nan);
    v("z", t.has_position ? t.position.z() : nan);
    v("vx", t.has_velocity ? t.velocity.x() : nan);
    v("vy", t.has_velocity ? t.velocity.y() : nan);
    v("vz", t.has_velocity ? t.velocity.z() : nan);
    csv_ << frame->index << ',' << frame->timestamp << ',' << t.tracked << ',' << t.detected;
    for (std::size_t i = 2; i < m.values.size(); ++i) {
      if (i == 6) csv_ << ',' << (t.tracked ? t.box.width : nan) << ',' << (t.tracked ? t.box.height : nan);
      csv_ << ',' << std::get<double>(m.values[i].second);
    }
    csv_ << '\n';
    out.emit("track", std::move(m), in.timestamp("frames"));
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    auto& ctx = context();
    ctx.metric("frames", static_cast<double>(frames_));
    ctx.metric("tracked_fraction", frames_ > 0 ? static_cast<double>(tracked_) / frames_ : 0.0);
    ctx.metric("detections", tracker_ ? tracker_->detections() : 0);
    ctx.metric("losses", tracker_ ? tracker_->losses() : 0);
    if (!track_file_.empty()) write_file_atomically(ctx.artifact_path(track_file_), csv_.str());
  }

 private:
  TemplateTrackerOptions o_;
  std::vector<std::int64_t> roi_;
  std::string template_file_, track_file_;
  std::unique_ptr<TemplateTracker> tracker_;
  std::ostringstream csv_;
  int frames_ = 0, tracked_ = 0;
};

}  // namespace
}  // namespace mspipe::segmentation

MSPIPE_STAGE(mspipe::segmentation::TrackTemplateStage)

// segmentation.track_instrument: features inside the instrument mask tracked
// frame to frame, and the instrument's 3-D points (adapter over
// instrument_tracker.hpp).
#include <cmath>
#include <memory>
#include <sstream>

#include "instrument_tracker.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/keypoints.hpp"
#include "mspipe/payloads/point_cloud.hpp"
#include "mspipe/plugin.hpp"
#include "stage_util.hpp"

namespace mspipe::segmentation {
namespace {

class TrackInstrumentStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("segmentation.track_instrument",
                     "Shi-Tomasi features inside the instrument mask tracked with Lucas-Kanade; 3-D points from depth")
        .description(
            "Takes each frame's `mask` as the instrument mask (connect segmentation.instruments or "
            "segmentation.labels_to_mask before it). Features are seeded inside the mask, tracked with pyramidal "
            "Lucas-Kanade flow (forward-backward checked) and dropped when they land outside the next mask. "
            "`features`: the tracked points, class_id = track id, response = age in frames. `cloud`: with depth, "
            "every cloud_stride_px-th masked pixel in the camera frame (frame 'camera', m). Artifact track.csv: "
            "per frame the features' centroid and counts. Metrics: mean_features, mean_tracked_fraction (carried "
            "over / total), frames_without_features.")
        .input<Frame>("frames", "frames whose mask marks the instruments (depth optional)")
        .output<Keypoints>("features", "tracked features, class_id = track id")
        .output<PointCloud>("cloud", "instrument points from depth (camera frame)")
        .param(ParamSpec::integer("max_features", 200).min(1).help("features kept on the instruments"))
        .param(ParamSpec::real("feature_distance_px", 5).min(0).unit("px").help("between features"))
        .param(ParamSpec::integer("mask_erode_px", 2).range(0, 50).unit("px").help("new features keep off the edge"))
        .param(ParamSpec::integer("lk_window_px", 21).range(5, 101).unit("px").help("Lucas-Kanade window (odd)"))
        .param(ParamSpec::integer("lk_levels", 3).range(0, 8).help("pyramid levels"))
        .param(ParamSpec::real("max_flow_error_px", 1.0).greater_than(0).unit("px").help("forward-backward check"))
        .param(ParamSpec::integer("cloud_stride_px", 2).range(1, 64).unit("px").help("cloud subsampling"))
        .param(ParamSpec::artifact("track_file", "instrument_track.csv").help("artifact ('' for none)"));
  }

  void configure(const Params& p) override {
    InstrumentTrackerOptions o;
    o.max_features = static_cast<int>(p.integer("max_features"));
    o.feature_distance_px = p.real("feature_distance_px");
    o.mask_erode_px = static_cast<int>(p.integer("mask_erode_px"));
    o.lk_window_px = static_cast<int>(p.integer("lk_window_px"));
    o.lk_levels = static_cast<int>(p.integer("lk_levels"));
    o.max_flow_error_px = p.real("max_flow_error_px");
    o.cloud_stride_px = static_cast<int>(p.integer("cloud_stride_px"));
    check_options(context(), o);
    tracker_ = std::make_unique<InstrumentTracker>(o);
    track_file_ = p.text("track_file");
    csv_ << "frame,timestamp,features,tracked,added,centroid_u,centroid_v,cloud_points\n";
  }

  Flow process(const Inputs& in, Outputs& out) override {
    const auto frame = in.get<Frame>("frames");
    const std::string name = frame_name(frame->source, frame->index);
    if (frame->mask.empty())
      throw DataError(name, "the frame has no instrument mask (feed a segmentation stage first)");
    InstrumentTrack t;
    try {
      t = tracker_->update(frame->image, frame->mask, frame->depth, frame->camera);
    } catch (const std::invalid_argument& e) {
      throw DataError(name, e.what());
    }
    Keypoints k;
    k.timestamp = frame->timestamp;
    k.frame_index = frame->index;
    for (const TrackedFeature& f : t.features) {
      cv::KeyPoint kp(f.point, 7.0f, -1.0f, static_cast<float>(f.age), 0, static_cast<int>(f.id));
      k.keypoints.push_back(kp);
    }
    auto cloud = std::make_shared<PointCloud::Cloud>();
    cloud->reserve(t.cloud.size());
    for (const ColouredPoint& c : t.cloud) {
      PointCloud::Point p;
      p.x = c.position.x();
      p.y = c.position.y();
      p.z = c.position.z();
      p.b = c.bgr[0];
      p.g = c.bgr[1];
      p.r = c.bgr[2];
      p.normal_x = p.normal_y = p.normal_z = 0.0f;
      cloud->push_back(p);
    }
    PointCloud pc;
    pc.timestamp = frame->timestamp;
    pc.points = cloud;
    pc.frame = "camera";
    ++frames_;
    features_sum_ += static_cast<double>(t.features.size());
    if (!t.features.empty()) {
      tracked_sum_ += static_cast<double>(t.tracked) / static_cast<double>(t.features.size());
    } else {
      ++empty_frames_;
    }
    csv_ << frame->index << ',' << frame->timestamp << ',' << t.features.size() << ',' << t.tracked << ',' << t.added
         << ',' << (t.valid ? t.centroid.x : std::nan("")) << ',' << (t.valid ? t.centroid.y : std::nan("")) << ','
         << t.cloud.size() << '\n';
    const double ts = in.timestamp("frames");
    out.emit("features", std::move(k), ts);
    out.emit("cloud", std::move(pc), ts);
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    auto& ctx = context();
    if (frames_ > 0) {
      ctx.metric("mean_features", features_sum_ / frames_);
      const int with = frames_ - empty_frames_;
      ctx.metric("mean_tracked_fraction", with > 0 ? tracked_sum_ / with : 0.0);
    }
    ctx.metric("frames_without_features", static_cast<double>(empty_frames_));
    if (!track_file_.empty()) write_file_atomically(ctx.artifact_path(track_file_), csv_.str());
  }

 private:
  std::unique_ptr<InstrumentTracker> tracker_;
  std::string track_file_;
  std::ostringstream csv_;
  int frames_ = 0, empty_frames_ = 0;
  double features_sum_ = 0.0, tracked_sum_ = 0.0;
};

}  // namespace
}  // namespace mspipe::segmentation

MSPIPE_STAGE(mspipe::segmentation::TrackInstrumentStage)

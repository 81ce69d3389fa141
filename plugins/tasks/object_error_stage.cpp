// tasks.object_error: a tracked object against its ground truth (adapter over
// object_error.hpp), for evaluation only.
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "mspipe/artifact.hpp"
#include "mspipe/payloads/tracked_object.hpp"
#include "mspipe/plugin.hpp"
#include "object_error.hpp"

namespace mspipe::tasks {
namespace {

class ObjectErrorStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("tasks.object_error", "A tracked object against its ground truth (mm and px)")
        .description(
            "Zips the estimate with the truth (same frame, e.g. world) and reports samples, tracked_fraction, "
            "error_mm_median / _mean / _max over the tracked samples and pixel_error_median / _max where both "
            "carry a pixel. Artifact: tracking_file (time, tracked, error_mm, pixel_error, estimate and truth).")
        .input<TrackedObject>("object", "the estimate")
        .input<TrackedObject>("truth", "the ground truth, zipped")
        .param(ParamSpec::artifact("tracking_file", "tracking.csv").help("artifact ('' for none)"));
  }

  void configure(const Params& p) override {
    file_ = p.text("tracking_file");
    csv_.precision(6);
    csv_ << std::fixed
         << "time_s,tracked,error_mm,pixel_error,x_mm,y_mm,z_mm,true_x_mm,true_y_mm,true_z_mm,u,v,true_u,true_v\n";
  }

  Flow process(const Inputs& in, Outputs&) override {
    const auto o = in.get<TrackedObject>("object");
    const auto g = in.get<TrackedObject>("truth");
    ObjectErrorSample s;
    try {
      s = object_error(*o, *g);
    } catch (const std::invalid_argument& e) {
      throw DataError("input 'truth'", e.what());
    }
    s.time = in.timestamp("object");
    samples_.push_back(s);
    const Eigen::Vector3d p = o->position * 1e3, q = g->position * 1e3;
    csv_ << s.time << ',' << (s.tracked ? 1 : 0) << ',' << s.error * 1e3 << ',' << s.pixel_error << ',' << p.x() << ','
         << p.y() << ',' << p.z() << ',' << q.x() << ',' << q.y() << ',' << q.z() << ',' << o->pixel.x() << ','
         << o->pixel.y() << ',' << g->pixel.x() << ',' << g->pixel.y() << '\n';
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    auto& ctx = context();
    const ObjectErrorSummary r = summarise(samples_);
    ctx.metric("samples", r.samples);
    ctx.metric("tracked_fraction", r.tracked_fraction);
    if (r.tracked > 0) {
      ctx.metric("error_mm_median", r.median * 1e3);
      ctx.metric("error_mm_mean", r.mean * 1e3);
      ctx.metric("error_mm_max", r.max * 1e3);
    }
    if (std::isfinite(r.pixel_median)) {
      ctx.metric("pixel_error_median", r.pixel_median);
      ctx.metric("pixel_error_max", r.pixel_max);
    }
    if (!file_.empty()) write_file_atomically(ctx.artifact_path(file_), csv_.str());
  }

 private:
  std::string file_;
  std::ostringstream csv_;
  std::vector<ObjectErrorSample> samples_;
};

}  // namespace
}  // namespace mspipe::tasks

MSPIPE_STAGE(mspipe::tasks::ObjectErrorStage)

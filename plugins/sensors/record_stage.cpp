#include "frame_recorder.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe::sensors {
namespace {

class Record : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("sensors.record", "Writes a frame stream to a folder that sensors.tum_rgbd replays exactly")
        .input<Frame>("frames", "frames to record")
        .input<CameraPose>("poses", "poses to write as groundtruth.txt", kPortOptional)
        .param(
            ParamSpec::artifact("folder", "recording").help("folder name in the run's output folder"))
        .param(ParamSpec::text("depth_format", "float")
                   .one_of({"float", "png16"})
                   .help("depth as 32-bit float TIFF metres (exact) or 16-bit PNG scaled by depth_scale"))
        .param(ParamSpec::real("depth_scale", 5000).greater_than(0).unit("1/m").help("for png16 depth"));
  }
  void configure(const Params& p) override {
    RecorderOptions o;
    o.float_depth = p.text("depth_format") == "float";
    o.depth_scale = p.real("depth_scale");
    o.source["recorded_by"] = context().node_name();
    recorder_ = std::make_unique<FrameRecorder>(context().artifact_path(p.text("folder")), o);
  }
  Flow process(const Inputs& in, Outputs&) override {
    recorder_->add(*in.get<Frame>("frames"));
    if (auto pose = in.get<CameraPose>("poses")) recorder_->add_pose(*pose);
    return Flow::kContinue;
  }
  void finish(Outputs&) override {
    recorder_->finish();
    context().metric("frames", static_cast<double>(recorder_->frames()));
  }

 private:
  std::unique_ptr<FrameRecorder> recorder_;
};

}  // namespace
}  // namespace mspipe::sensors

MSPIPE_STAGE(mspipe::sensors::Record)

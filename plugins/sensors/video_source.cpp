#include "mspipe/plugin.hpp"
#include "sequence_source.hpp"
#include "video_sequence.hpp"

namespace mspipe::sensors {
namespace {

class VideoSource : public SequenceSource {
 public:
  static StageSpec spec() {
    StageSpec s = base_spec("sensors.video", "Any video file OpenCV reads");
    s.param(ParamSpec::path("path").help("video file"))
        .param(ParamSpec::real("rate_hz", 0).min(0).unit("Hz").help("frame rate for timestamps; 0: the file's"));
    return add_intrinsics_params(s);
  }

 protected:
  std::unique_ptr<FrameSequence> open(const Params& p) override {
    return std::make_unique<VideoSequence>(p.path("path"), read_intrinsics(p).value_or(CameraModel{}),
                                           p.real("rate_hz"));
  }
};

}  // namespace
}  // namespace mspipe::sensors

MSPIPE_STAGE(mspipe::sensors::VideoSource)

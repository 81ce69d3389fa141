#include "euroc_dataset.hpp"
#include "mspipe/plugin.hpp"
#include "sequence_source.hpp"

namespace mspipe::sensors {
namespace {

class EurocSource : public SequenceSource {
 public:
  static StageSpec spec() {
    return base_spec("sensors.euroc", "EuRoC/ASL dataset replay (mono or stereo), ground truth in the camera frame")
        .param(ParamSpec::path("path").help("sequence folder (holding mav0/) or mav0 itself"))
        .param(ParamSpec::texts("cameras", {"cam0"}).length(1, 2).help("camera folders: [cam0] or [cam0, cam1]"));
  }

 protected:
  std::unique_ptr<FrameSequence> open(const Params& p) override {
    return std::make_unique<EurocSequence>(p.path("path"), p.texts("cameras"));
  }
};

}  // namespace
}  // namespace mspipe::sensors

MSPIPE_STAGE(mspipe::sensors::EurocSource)

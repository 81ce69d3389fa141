#include <string>
#include <vector>

#include "euroc_dataset.hpp"
#include "mspipe/error.hpp"
#include "mspipe/plugin.hpp"
#include "sequence_source.hpp"

namespace mspipe::sensors {
namespace {

// A pipeline whose SLAM mode is an argument names both cameras and passes the mode here, so a
// monocular run never opens the second camera (which a monocular recording does not have).
std::vector<std::string> cameras_for_mode(std::vector<std::string> cameras, const std::string& mode) {
  if (mode == "monocular") cameras.resize(1);
  if (mode == "stereo" && cameras.size() != 2)
    throw ConfigError("mode: stereo needs two cameras, e.g. cameras: [cam0, cam1] (got " +
                      std::to_string(cameras.size()) + ")");
  return cameras;
}

class EurocSource : public SequenceSource {
 public:
  static StageSpec spec() {
    return base_spec("sensors.euroc", "EuRoC/ASL dataset replay (mono or stereo), ground truth in the camera frame")
        .param(ParamSpec::path("path").help("sequence folder (holding mav0/) or mav0 itself"))
        .param(ParamSpec::texts("cameras", {"cam0"}).length(1, 2).help("camera folders: [cam0] or [cam0, cam1]"))
        .param(ParamSpec::text("mode", "listed")
                   .one_of({"listed", "monocular", "stereo"})
                   .help("monocular opens only the first of `cameras`, stereo needs two, listed (the default) opens "
                         "them all: one pipeline argument then chooses the SLAM mode and the cameras together"));
  }

 protected:
  std::unique_ptr<FrameSequence> open(const Params& p) override {
    return std::make_unique<EurocSequence>(p.path("path"), cameras_for_mode(p.texts("cameras"), p.text("mode")));
  }
};

}  // namespace
}  // namespace mspipe::sensors

MSPIPE_STAGE(mspipe::sensors::EurocSource)

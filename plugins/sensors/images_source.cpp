#include "image_sequence.hpp"
#include "mspipe/plugin.hpp"
#include "sequence_source.hpp"

namespace mspipe::sensors {
namespace {

class ImagesSource : public SequenceSource {
 public:
  static StageSpec spec() {
    StageSpec s = base_spec("sensors.images", "A folder or glob of images, mono or left/right pairs");
    s.param(ParamSpec::path("images").help("folder, or a path with * and ? in the file name (left images)"))
        .param(ParamSpec::path("right", "").help("folder or glob of the right images (stereo); '' for mono"))
        .param(ParamSpec::text("timestamps", "rate")
                   .one_of({"rate", "names"})
                   .help("from a fixed rate, or the number in each file name"))
        .param(ParamSpec::real("rate_hz", 30).greater_than(0).unit("Hz").help("frame rate for timestamps: rate"))
        .param(ParamSpec::text("name_unit", "ns")
                   .one_of({"s", "ms", "us", "ns"})
                   .help("unit of the numbers in file names"));
    return add_intrinsics_params(s);
  }

 protected:
  std::unique_ptr<FrameSequence> open(const Params& p) override {
    ImageSequenceOptions o;
    o.left = p.path("images");
    o.right = p.path("right");
    o.timestamps = p.text("timestamps");
    o.rate_hz = p.real("rate_hz");
    const std::string unit = p.text("name_unit");
    o.name_unit_s = unit == "s" ? 1.0 : unit == "ms" ? 1e-3 : unit == "us" ? 1e-6 : 1e-9;
    if (auto k = read_intrinsics(p)) o.camera = o.camera_right = *k;
    return std::make_unique<ImageSequence>(o);
  }
};

}  // namespace
}  // namespace mspipe::sensors

MSPIPE_STAGE(mspipe::sensors::ImagesSource)

#include "mspipe/plugin.hpp"
#include "sequence_source.hpp"
#include "tum_rgbd_dataset.hpp"

namespace mspipe::sensors {
namespace {

class TumRgbdSource : public SequenceSource {
 public:
  static StageSpec spec() {
    StageSpec s =
        base_spec("sensors.tum_rgbd", "TUM RGB-D folder replay (rgb.txt/depth.txt), also what sensors.record writes");
    s.param(ParamSpec::path("path").help("folder holding rgb.txt and depth.txt"))
        .param(ParamSpec::text("depth", "auto")
                   .one_of({"auto", "required", "none"})
                   .help("depth.txt: auto (required for a TUM dataset, optional for a sensors.record folder), "
                         "required, or none (colour only)"))
        .param(ParamSpec::real("depth_scale", 5000).greater_than(0).unit("1/m").help("16-bit depth units per metre"))
        .param(ParamSpec::real("max_difference", 0.02).min(0).unit("s").help("rgb/depth association tolerance"));
    return add_intrinsics_params(s);
  }

 protected:
  std::unique_ptr<FrameSequence> open(const Params& p) override {
    TumRgbdOptions o;
    const std::string depth = p.text("depth");
    o.depth = depth == "required" ? TumDepth::kRequired : depth == "none" ? TumDepth::kNone : TumDepth::kAuto;
    o.depth_scale = p.real("depth_scale");
    o.max_difference = p.real("max_difference");
    o.camera = read_intrinsics(p);
    auto seq = std::make_unique<TumRgbdSequence>(p.path("path"), o);
    if (seq->default_intrinsics())
      context().warn("no intrinsics given and no metadata.yaml: using TUM's defaults fx=fy=525, cx=319.5, cy=239.5");
    return seq;
  }
};

}  // namespace
}  // namespace mspipe::sensors

MSPIPE_STAGE(mspipe::sensors::TumRgbdSource)

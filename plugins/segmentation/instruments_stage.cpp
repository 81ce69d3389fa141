// segmentation.instruments: the colour-purity instrument mask (thesis eq. 4.11)
// as a stage (adapter over colour_purity.hpp).
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "colour_purity.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/plugin.hpp"
#include "segmentation_metrics.hpp"
#include "stage_util.hpp"

namespace mspipe::segmentation {
namespace {

class InstrumentsStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("segmentation.instruments", "Instrument mask by colour purity (thesis eq. 4.11) and morphology")
        .description(
            "Marks achromatic pixels (colour purity S' = 1 - min(R,G,B)/max(R,G,B) at most max_purity; 'standard' "
            "uses the HSI saturation of eq. 4.10) as instrument, then median-filters, opens, closes and drops "
            "small components. Emits each frame with `mask` replaced by the instrument mask (255 on "
            "instruments). With evaluate, the input frame's own mask is the ground truth (the synthetic scene's "
            "instrument mask): metrics iou (all pixels pooled), iou_mean, iou_min (per frame), precision, recall. "
            "overlay_file: the first frame with the mask's outline, an image artifact.")
        .input<Frame>("frames", "BGR frames")
        .output<Frame>("frames", "the frames with mask = instrument mask")
        .param(ParamSpec::text("measure", "modified").one_of({"modified", "standard"}).help("eq. 4.11 or eq. 4.10"))
        .param(ParamSpec::real("max_purity", 0.25).range(0.001, 0.999).help("instrument when purity <= this"))
        .param(ParamSpec::integer("min_brightness", 8).range(0, 254).help("darker pixels (max channel) are ignored"))
        .param(ParamSpec::integer("median_px", 5).range(1, 31).unit("px").help("median filter aperture (odd)"))
        .param(ParamSpec::integer("open_px", 5).range(0, 101).unit("px").help("opening kernel, 0: none"))
        .param(ParamSpec::integer("close_px", 9).range(0, 101).unit("px").help("closing kernel, 0: none"))
        .param(ParamSpec::integer("min_area_px", 300).min(0).unit("px").help("smaller components are dropped"))
        .param(ParamSpec::flag("evaluate", false).help("score against the input frames' masks (ground truth)"))
        .param(ParamSpec::artifact("overlay_file", "").help("artifact: first frame with the mask outline ('' none)"));
  }

  void configure(const Params& p) override {
    options_.measure = *parse_purity_measure(p.text("measure"));
    options_.max_purity = p.real("max_purity");
    options_.min_brightness = static_cast<int>(p.integer("min_brightness"));
    options_.median_px = static_cast<int>(p.integer("median_px"));
    options_.open_px = static_cast<int>(p.integer("open_px"));
    options_.close_px = static_cast<int>(p.integer("close_px"));
    options_.min_area_px = static_cast<int>(p.integer("min_area_px"));
    check_options(context(), options_);
    evaluate_ = p.flag("evaluate");
    overlay_file_ = p.text("overlay_file");
  }

  Flow process(const Inputs& in, Outputs& out) override {
    const auto frame = in.get<Frame>("frames");
    if (frame->image.type() != CV_8UC3) {
      throw DataError(frame_name(frame->source, frame->index),
                      "segmentation.instruments needs a BGR (CV_8UC3) image, got OpenCV type " +
                          std::to_string(frame->image.type()));
    }
    Frame result = *frame;
    result.mask = segment_instruments(frame->image, options_);
    if (evaluate_) {
      if (frame->mask.empty() || frame->mask.size() != frame->image.size()) {
        throw DataError(frame_name(frame->source, frame->index),
                        "evaluate is set but the frame has no ground-truth mask of the image's size");
      }
      const MaskScore s = score_mask(result.mask, frame->mask);
      total_ += s;
      iou_sum_ += s.iou();
      iou_min_ = std::min(iou_min_, s.iou());
      ++frames_;
    }
    if (!overlay_file_.empty() && !overlay_written_) {
      cv::Mat overlay = frame->image.clone();
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(result.mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      cv::drawContours(overlay, contours, -1, cv::Scalar(0, 255, 0), 2);
      write_image_artifact(context(), overlay_file_, overlay);
      overlay_written_ = true;
    }
    out.emit("frames", std::move(result), in.timestamp("frames"));
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    if (!evaluate_ || frames_ == 0) return;
    auto& ctx = context();
    ctx.metric("iou", total_.iou());
    ctx.metric("iou_mean", iou_sum_ / frames_);
    ctx.metric("iou_min", iou_min_);
    ctx.metric("precision", total_.precision());
    ctx.metric("recall", total_.recall());
    ctx.metric("frames_evaluated", static_cast<double>(frames_));
  }

 private:
  InstrumentSegmentationOptions options_;
  bool evaluate_ = false;
  std::string overlay_file_;
  bool overlay_written_ = false;
  MaskScore total_;
  double iou_sum_ = 0.0, iou_min_ = std::numeric_limits<double>::infinity();
  int frames_ = 0;
};

}  // namespace
}  // namespace mspipe::segmentation

MSPIPE_STAGE(mspipe::segmentation::InstrumentsStage)

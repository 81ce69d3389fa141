// segmentation.labels_to_mask: a binary mask of chosen classes from a label
// image, for the SLAM's feature masks (adapter over label_table.hpp).
#include "label_table.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/label_image.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "mspipe/plugin.hpp"
#include "stage_util.hpp"

namespace mspipe::segmentation {
namespace {

class LabelsToMaskStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("segmentation.labels_to_mask", "Binary mask of chosen label classes (e.g. the dynamic ones)")
        .description(
            "Sets each frame's `mask` to 255 where its label is one of `classes` (dilated by dilate_px), so that "
            "feature extractors skip those pixels. The labels come from the `labels` input when it is connected "
            "(a segmentation.semantic output, zipped with the frames), else from the frame's own `labels`. Class "
            "names must be mspipe labels (or in label_table); they are looked up in the label image's table "
            "(a class that table lacks never occurs), or in label_table, or in mspipe's label set. "
            "combine: 'replace' the frame's mask or take the 'union' with it. Metric: mask_fraction (mean share "
            "of masked pixels).")
        .input<Frame>("frames", "frames (with labels unless `labels` is connected)")
        .input<LabelImage>("labels", "label images, one per frame", kPortOptional)
        .output<Frame>("frames", "the frames with mask set")
        .param(ParamSpec::texts("classes", {"instrument", "saras_instrument"}).length(1, 256).help("label names"))
        .param(ParamSpec::integer("dilate_px", 0).range(0, 200).unit("px").help("dilation radius"))
        .param(ParamSpec::text("combine", "replace").one_of({"replace", "union"}).help("with the frame's own mask"))
        .param(ParamSpec::path("label_table").optional().help("names for frame labels (default: mspipe's labels)"));
  }

  void configure(const Params& p) override {
    classes_ = p.texts("classes");
    dilate_px_ = static_cast<int>(p.integer("dilate_px"));
    union_ = p.text("combine") == "union";
    const std::vector<LabelInfo> table =
        p.has("label_table") ? read_label_table(p.path("label_table")) : surgical_labels();
    try {
      frame_ids_ = label_ids(table, classes_);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(std::string("classes: ") + e.what());
    }
  }

  Flow process(const Inputs& in, Outputs& out) override {
    const auto frame = in.get<Frame>("frames");
    const auto labels = in.get<LabelImage>("labels");
    const std::string name = frame_name(frame->source, frame->index);
    cv::Mat ids_image = labels ? labels->labels : frame->labels;
    if (ids_image.empty()) throw DataError(name, "no labels: connect `labels` or feed frames that carry labels");
    std::vector<int> ids = frame_ids_;
    if (labels && !labels->table.empty()) {
      // The image's own table decides; a class it lacks (a model that has no saras_instrument) never occurs.
      ids.clear();
      for (const std::string& c : classes_) {
        for (const LabelInfo& l : labels->table) {
          if (l.name == c) ids.push_back(l.id);
        }
      }
    }
    Frame result = *frame;
    cv::Mat mask = labels_to_mask(ids_image, ids, dilate_px_);
    if (mask.size() != frame->image.size()) {
      throw DataError(name, "the labels are " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                                " but the image is " + std::to_string(frame->image.cols) + "x" +
                                std::to_string(frame->image.rows));
    }
    if (union_ && !frame->mask.empty() && frame->mask.size() == mask.size()) mask |= (frame->mask != 0);
    fraction_sum_ += static_cast<double>(cv::countNonZero(mask)) / static_cast<double>(mask.total());
    ++frames_;
    result.mask = mask;
    out.emit("frames", std::move(result), in.timestamp("frames"));
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    if (frames_ > 0) context().metric("mask_fraction", fraction_sum_ / frames_);
  }

 private:
  std::vector<std::string> classes_;
  std::vector<int> frame_ids_;
  int dilate_px_ = 0;
  bool union_ = false;
  double fraction_sum_ = 0.0;
  int frames_ = 0;
};

}  // namespace
}  // namespace mspipe::segmentation

MSPIPE_STAGE(mspipe::segmentation::LabelsToMaskStage)

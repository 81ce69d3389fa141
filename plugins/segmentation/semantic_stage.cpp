// segmentation.semantic: per-pixel labels from an ONNX network (adapter over
// semantic_segmenter.hpp and label_table.hpp).
#include <cmath>
#include <memory>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "label_table.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/label_image.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "mspipe/plugin.hpp"
#include "segmentation_metrics.hpp"
#include "semantic_segmenter.hpp"
#include "stage_util.hpp"

namespace mspipe::segmentation {
namespace {

class SemanticStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("segmentation.semantic", "Per-pixel anatomy and instrument labels from an ONNX network (cv::dnn)")
        .description(
            "Runs the model (ONNX, OpenCV's dnn, CPU) on each frame resized to input_width x input_height and "
            "labels every pixel with the best of its scores; label_table names and colours the model's output "
            "channels (channel name red green blue per line, names from mspipe's label set), so any model with "
            "that interface can be dropped in, and the labels written are mspipe label ids whatever the model. "
            "Shipped: models/endoscapes_unet.onnx (real cholecystectomy frames, tools/train_real_segmentation.py; "
            "input 320x192) and models/surgical_unet.onnx (the synthetic scene, Table 7.1, "
            "tools/train_segmentation.py; input 160x120). A model that is not ONNX, whose output channels differ "
            "from the table's labels, or a table naming an unknown label is a data error (exit 65). With "
            "evaluate, the frames' own labels are the ground truth: metrics miou, pixel_accuracy, iou.<label> "
            "per label present, instrument_iou (the instrument_labels against the frames' masks), and "
            "per_class_iou.csv. overlay_file: the label colours blended over frame overlay_frame.")
        .input<Frame>("frames", "BGR frames")
        .output<Frame>("frames", "the frames with `labels` set (8-bit table ids)")
        .output<LabelImage>("labels", "the label image with its table")
        .param(
            ParamSpec::path("model", "")
                .help(
                    "ONNX model file; '': no network, the frames pass through unlabelled (a pipeline argument can make "
                    "the network optional)"))
        .param(ParamSpec::path("label_table", "")
                   .help("label table file: id name red green blue per line "
                         "(required with a model)"))
        .param(ParamSpec::integer("input_width", 160).range(8, 4096).unit("px").help("network input width"))
        .param(ParamSpec::integer("input_height", 120).range(8, 4096).unit("px").help("network input height"))
        .param(ParamSpec::real("scale", 1.0 / 255.0).greater_than(0).help("input = (pixel - mean) * scale"))
        .param(ParamSpec::real("mean", 0.0).range(0, 255).help("subtracted from every channel"))
        .param(ParamSpec::flag("swap_rb", false).help("feed RGB instead of BGR"))
        .param(ParamSpec::flag("upsample_scores", true).help("resize scores (true) or labels (false) to the frame"))
        .param(ParamSpec::flag("evaluate", false).help("score against the frames' labels (ground truth)"))
        .param(ParamSpec::texts("instrument_labels", {"instrument", "saras_instrument"})
                   .help("labels that make up the instrument mask (evaluate)"))
        .param(ParamSpec::artifact("overlay_file", "semantic_overlay.png").help("artifact ('' for none)"))
        .param(ParamSpec::integer("overlay_frame", 0).min(0).help("index (in this stream) of the overlay's frame"));
  }

  void configure(const Params& p) override {
    if (p.path("model").empty()) {
      if (p.flag("evaluate")) throw ConfigError("evaluate needs a model");
      return;  // pass-through
    }
    if (p.path("label_table").empty())
      throw ConfigError("a model needs its label_table (the names of its output channels)");
    SemanticModelOptions o;
    o.input_width = static_cast<int>(p.integer("input_width"));
    o.input_height = static_cast<int>(p.integer("input_height"));
    o.scale = p.real("scale");
    o.mean = p.real("mean");
    o.swap_rb = p.flag("swap_rb");
    o.upsample_scores = p.flag("upsample_scores");
    check_options(context(), o);
    std::vector<LabelInfo> table = read_model_label_table(p.path("label_table"));
    try {
      // Labels are mspipe ids whatever the model: a name its table lacks just never occurs.
      instrument_ids_ = label_ids(surgical_labels(), p.texts("instrument_labels"));
    } catch (const std::invalid_argument& e) {
      throw ConfigError(std::string("instrument_labels: ") + e.what());
    }
    segmenter_ = std::make_unique<SemanticSegmenter>(p.path("model"), table, o);
    evaluate_ = p.flag("evaluate");
    overlay_file_ = p.text("overlay_file");
    overlay_frame_ = static_cast<std::uint64_t>(p.integer("overlay_frame"));
    // Ids are mspipe's labels (a table may skip some): the matrix spans them all.
    confusion_ = std::make_unique<ConfusionMatrix>(static_cast<int>(surgical_labels().size()));
  }

  Flow process(const Inputs& in, Outputs& out) override {
    const auto frame = in.get<Frame>("frames");
    if (!segmenter_) {  // no network: the frames as they came, no labels
      out.emit("frames", Frame(*frame), in.timestamp("frames"));
      return Flow::kContinue;
    }
    const std::string name = frame_name(frame->source, frame->index);
    if (frame->image.type() != CV_8UC3 && frame->image.type() != CV_8UC1 && frame->image.type() != CV_8UC4)
      throw DataError(name,
                      "needs an 8-bit BGR, BGRA or grey image, got OpenCV type " + std::to_string(frame->image.type()));
    LabelImage labels;
    labels.timestamp = frame->timestamp;
    labels.frame_index = frame->index;
    labels.labels = segmenter_->segment(frame->image);
    labels.table = segmenter_->table();
    if (evaluate_) score(*frame, labels.labels, name);
    if (!overlay_file_.empty() && seen_ == overlay_frame_) {
      cv::Mat bgr = frame->image;
      if (bgr.type() == CV_8UC1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
      if (bgr.type() == CV_8UC4) cv::cvtColor(bgr, bgr, cv::COLOR_BGRA2BGR);
      write_image_artifact(context(), overlay_file_, overlay_labels(bgr, labels.labels, labels.table));
    }
    ++seen_;
    Frame result = *frame;
    result.labels = labels.labels;
    const double t = in.timestamp("frames");
    out.emit("frames", std::move(result), t);
    out.emit("labels", std::move(labels), t);
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    if (!segmenter_ || !evaluate_ || evaluated_ == 0) return;
    auto& ctx = context();
    const auto& table = segmenter_->table();
    std::ostringstream csv;
    csv << "label,iou,truth_pixels\n";
    for (const LabelInfo& l : table) {
      const std::int64_t n = confusion_->truth_pixels(l.id);
      if (n == 0) continue;
      ctx.metric("iou." + l.name, confusion_->iou(l.id));
      csv << l.name << ',' << confusion_->iou(l.id) << ',' << n << '\n';
    }
    write_file_atomically(ctx.artifact_path("per_class_iou.csv"), csv.str());
    ctx.metric("miou", confusion_->mean_iou());
    ctx.metric("pixel_accuracy", confusion_->pixel_accuracy());
    if (instrument_frames_ > 0) ctx.metric("instrument_iou", instrument_.iou());
    ctx.metric("frames_evaluated", static_cast<double>(evaluated_));
  }

 private:
  void score(const Frame& frame, const cv::Mat& predicted, const std::string& name) {
    if (frame.labels.empty() || frame.labels.size() != predicted.size())
      throw DataError(name, "evaluate is set but the frame has no ground-truth labels of the image's size");
    cv::Mat truth = frame.labels;
    if (truth.type() == CV_16UC1) truth.convertTo(truth, CV_8U);  // ids of a <= 256-label table fit
    confusion_->add(predicted, truth);
    ++evaluated_;
    if (!frame.mask.empty() && frame.mask.size() == predicted.size()) {
      instrument_ += score_mask(labels_to_mask(predicted, instrument_ids_), frame.mask);
      ++instrument_frames_;
    }
  }

  std::unique_ptr<SemanticSegmenter> segmenter_;
  std::vector<int> instrument_ids_;
  bool evaluate_ = false;
  std::string overlay_file_;
  std::uint64_t overlay_frame_ = 0, seen_ = 0;
  std::unique_ptr<ConfusionMatrix> confusion_;
  MaskScore instrument_;
  int evaluated_ = 0, instrument_frames_ = 0;
};

}  // namespace
}  // namespace mspipe::segmentation

MSPIPE_STAGE(mspipe::segmentation::SemanticStage)

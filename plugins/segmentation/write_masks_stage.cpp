// segmentation.write_masks: one mask, label image and (for a few frames) overlay
// file per input image, named after the image, for users who segment their
// own frames (pipelines/segment_images.yaml).
#include <filesystem>
#include <map>
#include <string>

#include <opencv2/imgproc.hpp>

#include "label_table.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "mspipe/plugin.hpp"
#include "stage_util.hpp"

namespace mspipe::segmentation {
namespace {

namespace fs = std::filesystem;

// The output name of a frame: its image file's stem; a video's frames (source
// "clip.mp4#12") are clip_000012; frames without a source frame_000012.
std::string output_stem(const Frame& frame) {
  auto numbered = [](const std::string& base, std::uint64_t index) {
    std::string n = std::to_string(index);
    return base + "_" + std::string(n.size() < 6 ? 6 - n.size() : 0, '0') + n;
  };
  if (frame.source.empty()) return numbered("frame", frame.index);
  const auto hash = frame.source.rfind('#');
  if (hash != std::string::npos) return numbered(fs::path(frame.source.substr(0, hash)).stem().string(), frame.index);
  return fs::path(frame.source).stem().string();
}

class WriteMasksStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("segmentation.write_masks", "Writes each frame's mask and labels as files named after its image")
        .description(
            "For each frame: <masks_dir>/<stem>.png (8-bit, 255 where the frame's mask is set, 0 elsewhere: with "
            "segmentation.labels_to_mask before it, the instruments), <labels_dir>/<stem>.png (8-bit mspipe label "
            "ids, when the frame has labels) and, for the first `overlays` frames, <overlays_dir>/<stem>.jpg (the "
            "labels' colours over the image). <stem> is the image file's name without its extension, so the "
            "outputs have the input's size and name; two inputs with one stem are a data error (nothing is "
            "overwritten). Folders are inside the run's --out. Metrics: frames_written, mask_fraction (mean).")
        .input<Frame>("frames", "frames with a mask (and labels)")
        .param(ParamSpec::artifact("masks_dir", "masks").help("folder of the masks, inside --out"))
        .param(ParamSpec::artifact("labels_dir", "labels").help("folder of the label images, inside --out ('' for none)"))
        .param(ParamSpec::artifact("overlays_dir", "overlays").help("folder of the overlays, inside --out"))
        .param(ParamSpec::integer("overlays", 5).min(0).help("how many frames (the first) get an overlay"));
  }

  void configure(const Params& p) override {
    // Folders outside --out are refused here, before any data flows.
    for (const char* key : {"masks_dir", "labels_dir", "overlays_dir"}) context().artifact_path(p.text(key));
    masks_dir_ = p.text("masks_dir");
    labels_dir_ = p.text("labels_dir");
    overlays_dir_ = p.text("overlays_dir");
    if (masks_dir_.empty()) throw ConfigError("masks_dir: must not be empty");
    overlays_ = static_cast<std::uint64_t>(p.integer("overlays"));
  }

  Flow process(const Inputs& in, Outputs&) override {
    const auto frame = in.get<Frame>("frames");
    const std::string name = frame_name(frame->source, frame->index);
    if (frame->mask.empty())
      throw DataError(name, "the frame has no mask (put segmentation.labels_to_mask or .instruments before this)");
    if (frame->mask.size() != frame->image.size()) throw DataError(name, "the mask's size differs from the image's");
    const std::string stem = output_stem(*frame);
    const auto [seen, inserted] = sources_.emplace(stem, name);
    if (!inserted)
      throw DataError(name, "has the same output name '" + stem + "' as " + seen->second + ": rename one of them");

    const cv::Mat mask = frame->mask != 0;  // 255 / 0 whatever the producer wrote
    write(fs::path(masks_dir_) / (stem + ".png"), mask);
    mask_fraction_sum_ += static_cast<double>(cv::countNonZero(mask)) / static_cast<double>(mask.total());
    if (!labels_dir_.empty() && !frame->labels.empty()) {
      if (frame->labels.type() != CV_8UC1) throw DataError(name, "labels are not 8-bit (CV_8UC1)");
      write(fs::path(labels_dir_) / (stem + ".png"), frame->labels);
    }
    if (written_ < overlays_ && !overlays_dir_.empty()) {
      cv::Mat bgr = frame->image;
      if (bgr.type() == CV_8UC1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
      if (bgr.type() == CV_8UC4) cv::cvtColor(bgr, bgr, cv::COLOR_BGRA2BGR);
      cv::Mat overlay;
      if (!frame->labels.empty() && frame->labels.type() == CV_8UC1) {
        overlay = overlay_labels(bgr, frame->labels, surgical_labels());
      } else {
        overlay = bgr.clone();
        overlay.setTo(cv::Scalar(0, 255, 0), mask);
        cv::addWeighted(bgr, 0.5, overlay, 0.5, 0.0, overlay);
      }
      write(fs::path(overlays_dir_) / (stem + ".jpg"), overlay);
    }
    ++written_;
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    context().metric("frames_written", static_cast<double>(written_));
    if (written_ > 0) context().metric("mask_fraction", mask_fraction_sum_ / static_cast<double>(written_));
  }

 private:
  void write(const fs::path& relative, const cv::Mat& image) {
    const fs::path file = context().artifact_path(relative.string());
    fs::create_directories(file.parent_path());
    write_image_artifact(context(), relative.string(), image);
  }

  std::string masks_dir_, labels_dir_, overlays_dir_;
  std::uint64_t overlays_ = 0, written_ = 0;
  std::map<std::string, std::string> sources_;  // stem -> the frame that took it
  double mask_fraction_sum_ = 0.0;
};

}  // namespace
}  // namespace mspipe::segmentation

MSPIPE_STAGE(mspipe::segmentation::WriteMasksStage)

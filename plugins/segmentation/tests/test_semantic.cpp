#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgproc.hpp>

#include "label_table.hpp"
#include "mspipe/error.hpp"
#include "segmentation_metrics.hpp"
#include "semantic_segmenter.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::segmentation {
namespace {

namespace fs = std::filesystem;

const fs::path kModels = MSPIPE_SEGMENTATION_MODELS;

std::vector<LabelInfo> table() { return read_label_table(kModels / "surgical_labels.txt"); }

fs::path write_temp(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("mspipe_seg_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// The shipped network on held-out frames: seeds the training never saw
// (training used 11-16, its validation 21-22), at the network's input size.
TEST(SemanticSegmenter, ShippedModelOnHeldOutSyntheticFrames) {
  SemanticSegmenter seg(kModels / "surgical_unet.onnx", table(), {});
  EXPECT_EQ(seg.output_size(), cv::Size(160, 120));
  synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
  o.width = 160;
  o.height = 120;
  o.seed = 31;
  o.instruments = 3;
  o.breathing.enabled = true;
  o.tof = false;
  o.gt_points = 0;
  o.rate_hz = 3;
  const synthetic::SyntheticEndoscope scene(o);
  ConfusionMatrix c(static_cast<int>(seg.table().size()));
  MaskScore instruments;
  for (std::uint64_t k = 0; k < 40; k += 5) {
    const Frame f = scene.render(k).frame;
    const cv::Mat labels = seg.segment(f.image);
    ASSERT_EQ(labels.size(), f.image.size());
    c.add(labels, f.labels);
    instruments += score_mask(labels_to_mask(labels, {1}), f.mask);
  }
  std::printf("held-out mIoU %.3f, pixel accuracy %.3f, instrument IoU %.3f\n", c.mean_iou(), c.pixel_accuracy(),
              instruments.iou());
  // The shipped model measures 0.880 / 0.967 / 0.993 here (docs/segmentation.md); a retrained model must not
  // fall far below that.
  EXPECT_GT(c.mean_iou(), 0.80);
  EXPECT_GT(c.pixel_accuracy(), 0.93);
  EXPECT_GT(instruments.iou(), 0.95);
  EXPECT_GT(c.iou(9), 0.85);  // bladder
}

// Full-size frames are resized to the network and the labels come back at the
// frame's size; both upsampling modes agree on most pixels.
TEST(SemanticSegmenter, LabelsComeBackAtTheFrameSize) {
  synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
  o.width = 320;
  o.height = 240;
  o.seed = 32;
  o.tof = false;
  o.gt_points = 0;
  const Frame f = synthetic::SyntheticEndoscope(o).render(3).frame;
  SemanticModelOptions smooth;
  SemanticModelOptions blocky;
  blocky.upsample_scores = false;
  SemanticSegmenter a(kModels / "surgical_unet.onnx", table(), smooth);
  SemanticSegmenter b(kModels / "surgical_unet.onnx", table(), blocky);
  const cv::Mat la = a.segment(f.image), lb = b.segment(f.image);
  ASSERT_EQ(la.size(), cv::Size(320, 240));
  ASSERT_EQ(lb.size(), cv::Size(320, 240));
  EXPECT_GT(static_cast<double>(cv::countNonZero(la == lb)) / la.total(), 0.9);
  ConfusionMatrix c(14);
  c.add(la, f.labels);
  EXPECT_GT(c.pixel_accuracy(), 0.8);
  cv::Mat grey;
  cv::cvtColor(f.image, grey, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(a.segment(grey).size(), grey.size());  // grey input is accepted
}

TEST(SemanticSegmenter, TableNotMatchingTheModelIsADataError) {
  std::vector<LabelInfo> short_table = table();
  short_table.pop_back();
  try {
    SemanticSegmenter seg(kModels / "surgical_unet.onnx", short_table, {});
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), (kModels / "surgical_unet.onnx").string());
    EXPECT_NE(std::string(e.what()).find("gives 14 scores per pixel but the label table has 13 labels"),
              std::string::npos)
        << e.what();
  }
}

TEST(SemanticSegmenter, NonOnnxFilesAreDataErrors) {
  const fs::path text = write_temp("model.onnx", "this is a label table, not a network\n0 background 0 0 0\n");
  try {
    SemanticSegmenter seg(text, table(), {});
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), text.string());
    EXPECT_NE(std::string(e.what()).find("not an ONNX model"), std::string::npos) << e.what();
  }
  fs::remove(text);
  // The label table itself passed as the model.
  EXPECT_THROW(SemanticSegmenter(kModels / "surgical_labels.txt", table(), {}), DataError);
  EXPECT_THROW(SemanticSegmenter("/nonexistent/model.onnx", table(), {}), DataError);
  SemanticModelOptions bad;
  bad.input_width = 2;
  EXPECT_THROW(SemanticSegmenter(kModels / "surgical_unet.onnx", table(), bad), std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::segmentation

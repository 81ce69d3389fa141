// pipelines/segment_images.yaml as users run it: `mspipe run` on a folder of
// frames; the files it writes (names, sizes, values), refusals of bad models
// and tables, and, where ../shared/data is present, the instrument IoU of the
// masks it writes for the Endoscapes2023 test videos against the masks drawn
// by people.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "dataset_labels.hpp"
#include "label_table.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "run_command.hpp"
#include "scratch_dir.hpp"
#include "segmentation_metrics.hpp"

namespace mspipe::segmentation {
namespace {

namespace fs = std::filesystem;

const fs::path kSource = MSPIPE_SOURCE_DIR;
const fs::path kPipeline = kSource / "pipelines" / "segment_images.yaml";
const fs::path kModels = kSource / "plugins" / "segmentation" / "models";
// Below the pooled test-video IoU in docs/segmentation.md (0.717), with margin (see the last test).
constexpr double kRealTestIouBound = 0.60;

using RunResult = testing::CommandResult;
using testing::shell_quote;

RunResult run_pipeline(const std::string& args, const fs::path& out) {
  return testing::run_command(shell_quote(MSPIPE_BIN) + " run " + shell_quote(kPipeline.string()) + " --quiet --out " +
                              shell_quote(out.string()) + " " + args + " 2>&1");
}

// A frame that looks a little like surgery: reddish mottled tissue and a grey shaft.
cv::Mat fake_frame(int width, int height, int seed) {
  cv::Mat img(height, width, CV_8UC3);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(img, cv::RNG::NORMAL, cv::Scalar(60, 70, 170), cv::Scalar(15, 15, 25));
  cv::GaussianBlur(img, img, cv::Size(9, 9), 3);
  const cv::Point a(0, height * 3 / 4), b(width / 2, height / 2);
  cv::line(img, a, b, cv::Scalar(140, 140, 140), std::max(4, height / 8));
  return img;
}

double metric(const fs::path& out, const std::string& key) {
  const YAML::Node m = YAML::LoadFile((out / "metrics.json").string());
  return m[key] ? m[key].as<double>() : -1.0;
}

TEST(SegmentImagesPipeline, WritesAMaskAndALabelImagePerInputAtItsSize) {
  const fs::path dir = testing::scratch_dir("segment-images-in"), out = testing::scratch_dir("segment-images-out");
  cv::imwrite((dir / "frame_a.png").string(), fake_frame(640, 480, 1));
  cv::imwrite((dir / "frame_b.jpg").string(), fake_frame(301, 173, 2));  // odd size
  cv::Mat rgba;
  cv::cvtColor(fake_frame(854, 480, 3), rgba, cv::COLOR_BGR2BGRA);
  cv::imwrite((dir / "frame_c.png").string(), rgba);  // with alpha
  const RunResult r = run_pipeline("--set images=" + shell_quote(dir.string()) + " --set overlays=2", out);
  ASSERT_EQ(r.code, 0) << r.output;

  std::set<int> allowed;
  for (const LabelInfo& l : read_model_label_table(kModels / "endoscapes_unet_labels.txt")) allowed.insert(l.id);
  for (const auto& [stem, size] :
       {std::pair<std::string, cv::Size>{"frame_a", {640, 480}}, {"frame_b", {301, 173}}, {"frame_c", {854, 480}}}) {
    const cv::Mat mask = cv::imread((out / "masks" / (stem + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(mask.empty()) << stem;
    EXPECT_EQ(mask.type(), CV_8UC1);
    EXPECT_EQ(mask.size(), size) << stem;
    EXPECT_EQ(cv::countNonZero((mask != 0) & (mask != 255)), 0) << stem << ": values other than 0 and 255";
    const cv::Mat labels = cv::imread((out / "labels" / (stem + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(labels.empty()) << stem;
    EXPECT_EQ(labels.type(), CV_8UC1);
    EXPECT_EQ(labels.size(), size) << stem;
    for (int v = 0; v < 256; ++v) {
      if (!allowed.count(v)) {
        EXPECT_EQ(cv::countNonZero(labels == v), 0) << stem << ": label " << v;
      }
    }
    // The mask is exactly the instrument labels.
    EXPECT_EQ(cv::countNonZero((mask != 0) != (labels == surgical_label_id("instrument"))), 0) << stem;
  }
  EXPECT_TRUE(fs::exists(out / "overlays" / "frame_a.jpg"));
  EXPECT_TRUE(fs::exists(out / "overlays" / "frame_b.jpg"));
  EXPECT_FALSE(fs::exists(out / "overlays" / "frame_c.jpg"));
  EXPECT_EQ(metric(out, "write.frames_written"), 3.0);
}

TEST(SegmentImagesPipeline, TwoImagesWithOneStemAreRefusedNotOverwritten) {
  const fs::path dir = testing::scratch_dir("segment-images-stem"), out = testing::scratch_dir("segment-stem-out");
  cv::imwrite((dir / "x.png").string(), fake_frame(64, 48, 1));
  cv::imwrite((dir / "x.jpg").string(), fake_frame(64, 48, 2));
  const RunResult r = run_pipeline("--set images=" + shell_quote(dir.string()), out);
  EXPECT_EQ(r.code, 65) << r.output;
  EXPECT_NE(r.output.find("same output name 'x'"), std::string::npos) << r.output;
}

TEST(SegmentImagesPipeline, ABadModelOrTableIsRefusedNamingTheFile) {
  const fs::path dir = testing::scratch_dir("segment-images-bad"), out = testing::scratch_dir("segment-bad-out");
  cv::imwrite((dir / "f.png").string(), fake_frame(64, 48, 1));
  const std::string images = " --set images=" + shell_quote(dir.string());

  const fs::path not_onnx = dir / "model.onnx";
  std::ofstream(not_onnx) << "this is not a network\n";
  RunResult r = run_pipeline("--set model=" + shell_quote(not_onnx.string()) + images, out);
  EXPECT_EQ(r.code, 65) << r.output;
  EXPECT_NE(r.output.find(not_onnx.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not an ONNX model"), std::string::npos) << r.output;

  const fs::path short_table = dir / "short.txt";
  std::ofstream(short_table) << "0 background 0 0 0\n1 instrument 0 255 0\n";
  r = run_pipeline("--set label_table=" + shell_quote(short_table.string()) + images, out);
  EXPECT_EQ(r.code, 65) << r.output;
  EXPECT_NE(r.output.find("gives 7 scores per pixel but the label table has 2 labels"), std::string::npos) << r.output;

  const fs::path misspelt = dir / "misspelt.txt";
  std::ofstream(misspelt) << "0 background 0 0 0\n1 instrumnet 0 255 0\n";
  r = run_pipeline("--set label_table=" + shell_quote(misspelt.string()) + images, out);
  EXPECT_EQ(r.code, 65) << r.output;
  EXPECT_NE(r.output.find(misspelt.string() + ":2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("did you mean 'instrument'"), std::string::npos) << r.output;
}

// The masks the pipeline writes for the held-out test videos, scored against the people's masks. The bound sits
// below the pooled IoU in docs/segmentation.md (0.717 there); the synthetic-only network (0.08 there), colour
// purity (0.25) or a broken stage fails it.
TEST(SegmentImagesPipeline, RealTestVideosReachTheDocumentedInstrumentIoU) {
  const fs::path data = kSource / ".." / "shared" / "data" / "surgical_images" / "endoscapes_seg50";
  if (!fs::exists(data / "matches.json")) GTEST_SKIP() << data << " is missing";
  const fs::path dir = testing::scratch_dir("segment-images-real"), out = testing::scratch_dir("segment-real-out");
  const YAML::Node matches = YAML::LoadFile((data / "matches.json").string());
  int linked = 0;
  for (const auto& entry : matches) {
    if (entry.second["folders"][1].as<std::string>() != "test") continue;
    const std::string name = entry.first.as<std::string>();
    fs::create_symlink(fs::absolute(data / "images" / (name + ".jpg")), dir / (name + ".jpg"));
    ++linked;
  }
  ASSERT_EQ(linked, 74);
  const RunResult r = run_pipeline("--set images=" + shell_quote(dir.string()) + " --set overlays=0", out);
  ASSERT_EQ(r.code, 0) << r.output;
  const DatasetLabelMap map = read_dataset_label_map(kModels / "datasets" / "endoscapes2023.txt");
  MaskScore pooled;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string stem = e.path().stem().string();
    const cv::Mat truth_ids =
        map_dataset_labels(cv::imread((data / "masks" / (stem + ".png")).string(), cv::IMREAD_UNCHANGED), map, stem);
    const cv::Mat mask = cv::imread((out / "masks" / (stem + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(mask.size(), truth_ids.size()) << stem;
    const cv::Mat valid = truth_ids != kIgnoreLabel;
    pooled += score_mask((mask != 0) & valid, (truth_ids == surgical_label_id("instrument")) & valid);
  }
  EXPECT_GT(pooled.iou(), kRealTestIouBound) << "precision " << pooled.precision() << ", recall " << pooled.recall();
}

}  // namespace
}  // namespace mspipe::segmentation

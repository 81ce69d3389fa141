#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "dataset_labels.hpp"
#include "label_table.hpp"
#include "mspipe/error.hpp"
#include "mspipe/payloads/surgical_labels.hpp"

namespace mspipe::segmentation {
namespace {

namespace fs = std::filesystem;

fs::path write_temp(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("mspipe_seg_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

// The committed table is the thesis's Table 7.1 as the core defines it (its first 14 labels).
TEST(LabelTable, ShippedTableIsTable71) {
  const auto table = read_label_table(fs::path(MSPIPE_SEGMENTATION_MODELS) / "surgical_labels.txt");
  const auto& expected = surgical_labels();
  ASSERT_EQ(table.size(), 14u);
  ASSERT_GT(expected.size(), table.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    EXPECT_EQ(table[i].id, expected[i].id);
    EXPECT_EQ(table[i].name, expected[i].name);
    EXPECT_EQ(table[i].colour_bgr, expected[i].colour_bgr) << table[i].name;
  }
  const fs::path again = write_temp("roundtrip.txt", format_label_table(table));
  const auto reread = read_label_table(again);
  fs::remove(again);
  ASSERT_EQ(reread.size(), table.size());
  EXPECT_EQ(reread[13].colour_bgr, table[13].colour_bgr);
}

void expect_data_error(const std::string& text, int line, const std::string& fragment) {
  const fs::path p = write_temp("bad.txt", text);
  try {
    read_label_table(p);
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), p.string());
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
  fs::remove(p);
}

TEST(LabelTable, BadFilesNameTheLine) {
  expect_data_error("0 background 0 0 0\n1 tool 0 255\n", 2, "expected 'id name red green blue'");
  expect_data_error("# comment\n0 background 0 0 0\n2 tool 0 255 0\n", 3, "expected 1, got 2");
  expect_data_error("0 background 0 0 0\n1 tool 0 256 0\n", 2, "outside [0, 255]");
  expect_data_error("0 a 0 0 0\n1 a 1 1 1\n", 2, "repeats");
  expect_data_error("x background 0 0 0\n", 1, "no integer");
  expect_data_error("# nothing\n", 0, "no labels");
  EXPECT_THROW(read_label_table("/nonexistent/labels.txt"), DataError);
}

TEST(LabelTable, LabelsToMaskWithDilation) {
  cv::Mat labels = cv::Mat::zeros(50, 50, CV_8UC1);
  labels.at<std::uint8_t>(10, 10) = 1;
  labels(cv::Rect(30, 30, 5, 5)).setTo(9);
  labels.at<std::uint8_t>(40, 5) = 4;
  const auto ids = label_ids(surgical_labels(), {"instrument", "bladder"});
  ASSERT_EQ(ids, (std::vector<int>{1, 9}));
  const cv::Mat m = labels_to_mask(labels, ids);
  EXPECT_EQ(cv::countNonZero(m), 26);
  EXPECT_EQ(m.at<std::uint8_t>(40, 5), 0);
  const cv::Mat d = labels_to_mask(labels, ids, 2);
  EXPECT_EQ(d.at<std::uint8_t>(12, 10), 255);  // 2 px from the single pixel
  EXPECT_EQ(d.at<std::uint8_t>(13, 10), 0);
  EXPECT_EQ(d.at<std::uint8_t>(30, 28), 255);
  EXPECT_THROW(label_ids(surgical_labels(), {"spleen"}), std::invalid_argument);
}

// A network's table names mspipe labels; its channels get mspipe's ids.
TEST(ModelLabelTable, ChannelsGetMspipeIds) {
  const fs::path models = MSPIPE_SEGMENTATION_MODELS;
  const auto synthetic = read_model_label_table(models / "surgical_labels.txt");
  for (std::size_t c = 0; c < synthetic.size(); ++c) EXPECT_EQ(synthetic[c].id, static_cast<int>(c));
  const auto real = read_model_label_table(models / "endoscapes_unet_labels.txt");
  ASSERT_EQ(real.size(), 7u);
  const std::vector<std::string> names = {"background",    "instrument",  "cystic_plate", "calot_triangle",
                                          "cystic_artery", "cystic_duct", "gallbladder"};
  const std::vector<int> ids = {0, 1, 14, 15, 16, 17, 18};
  for (std::size_t c = 0; c < real.size(); ++c) {
    EXPECT_EQ(real[c].name, names[c]);
    EXPECT_EQ(real[c].id, ids[c]) << names[c];
    EXPECT_EQ(real[c].colour_bgr, surgical_labels()[static_cast<std::size_t>(ids[c])].colour_bgr) << names[c];
  }
}

TEST(ModelLabelTable, UnknownNameIsADataErrorWithItsLine) {
  const fs::path p = write_temp("model_table.txt", "0 background 0 0 0\n# a comment\n1 galbladder 255 255 0\n");
  try {
    read_model_label_table(p);
    ADD_FAILURE() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("did you mean 'gallbladder'"), std::string::npos) << e.what();
  }
  fs::remove(p);
}

// The shipped dataset mappings: every value of the datasets' READMEs.
TEST(DatasetLabelMap, ShippedMappingsReadTheDatasetsValues) {
  const fs::path dir = fs::path(MSPIPE_SEGMENTATION_MODELS) / "datasets";
  const DatasetLabelMap endoscapes = read_dataset_label_map(dir / "endoscapes2023.txt");
  EXPECT_EQ(endoscapes.id[0], surgical_label_id("background"));
  EXPECT_EQ(endoscapes.id[1], surgical_label_id("cystic_plate"));
  EXPECT_EQ(endoscapes.id[2], surgical_label_id("calot_triangle"));
  EXPECT_EQ(endoscapes.id[3], surgical_label_id("cystic_artery"));
  EXPECT_EQ(endoscapes.id[4], surgical_label_id("cystic_duct"));
  EXPECT_EQ(endoscapes.id[5], surgical_label_id("gallbladder"));
  EXPECT_EQ(endoscapes.id[6], surgical_label_id("instrument"));
  EXPECT_EQ(endoscapes.id[7], kIgnoreLabel);
  EXPECT_EQ(endoscapes.id[255], kIgnoreLabel);
  EXPECT_EQ(endoscapes.id[8], -1);
  const DatasetLabelMap clip = read_dataset_label_map(dir / "cholecseg8k_13class.txt");
  EXPECT_EQ(clip.id[31], surgical_label_id("instrument"));  // grasper
  EXPECT_EQ(clip.id[32], surgical_label_id("instrument"));  // L-hook
  EXPECT_EQ(clip.id[21], surgical_label_id("liver"));
  EXPECT_EQ(clip.id[12], surgical_label_id("fat"));
  EXPECT_EQ(clip.id[50], surgical_label_id("background"));
  const DatasetLabelMap binary = read_dataset_label_map(dir / "cholecseg8k_binary.txt");
  EXPECT_EQ(binary.id[255], surgical_label_id("instrument"));
  EXPECT_EQ(binary.id[0], 0);
}

TEST(DatasetLabelMap, MapsMasksAndRefusesUnlistedValues) {
  const fs::path p = write_temp("map.txt", "0 background\n6 instrument\n255 ignore\n");
  const DatasetLabelMap map = read_dataset_label_map(p);
  fs::remove(p);
  cv::Mat mask(2, 3, CV_8UC1, cv::Scalar(0));
  mask.at<std::uint8_t>(0, 1) = 6;
  mask.at<std::uint8_t>(1, 2) = 255;
  const cv::Mat ids = map_dataset_labels(mask, map, "m.png");
  EXPECT_EQ(ids.at<std::uint8_t>(0, 0), 0);
  EXPECT_EQ(ids.at<std::uint8_t>(0, 1), surgical_label_id("instrument"));
  EXPECT_EQ(ids.at<std::uint8_t>(1, 2), kIgnoreLabel);
  // A three-channel mask of equal channels reads as its first channel; unequal channels are refused.
  cv::Mat colour;
  cv::merge(std::vector<cv::Mat>{mask, mask, mask}, colour);
  EXPECT_EQ(cv::countNonZero(map_dataset_labels(colour, map, "c.png") != ids), 0);
  colour.at<cv::Vec3b>(0, 0)[2] = 6;
  EXPECT_THROW(map_dataset_labels(colour, map, "c.png"), DataError);
  mask.at<std::uint8_t>(1, 0) = 7;
  try {
    map_dataset_labels(mask, map, "m.png");
    ADD_FAILURE() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), "m.png");
    EXPECT_NE(std::string(e.what()).find("mask value 7 at pixel (0, 1)"), std::string::npos) << e.what();
  }
}

TEST(DatasetLabelMap, BadFilesNameTheLine) {
  auto expect = [](const std::string& text, int line, const std::string& fragment) {
    const fs::path p = write_temp("bad_map.txt", text);
    try {
      read_dataset_label_map(p);
      ADD_FAILURE() << "no error for:\n" << text;
    } catch (const DataError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
    fs::remove(p);
  };
  expect("0 background\n256 instrument\n", 2, "not an integer in [0, 255]");
  expect("0 background\nsix instrument\n", 2, "not an integer in [0, 255]");
  expect("0 background\n0 instrument\n", 2, "mapped already on line 1");
  expect("0 background\n6 instrumnet\n", 2, "did you mean 'instrument'");
  expect("0 background extra\n", 1, "expected 'value name'");
  expect("# nothing\n", 0, "maps no value");
  EXPECT_THROW(read_dataset_label_map("/nonexistent/map.txt"), DataError);
}

TEST(LabelTable, ColoursAndOverlay) {
  cv::Mat labels = cv::Mat::zeros(4, 4, CV_8UC1);
  labels.at<std::uint8_t>(1, 1) = 9;
  labels.at<std::uint8_t>(2, 2) = 200;  // not in the table
  const cv::Mat c = colourise_labels(labels, surgical_labels());
  EXPECT_EQ(c.at<cv::Vec3b>(1, 1), cv::Vec3b(255, 0, 255));  // bladder: magenta
  EXPECT_EQ(c.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(c.at<cv::Vec3b>(2, 2), cv::Vec3b(255, 255, 255));
  const cv::Mat grey(4, 4, CV_8UC3, cv::Scalar::all(100));
  const cv::Mat o = overlay_labels(grey, labels, surgical_labels(), 0.5);
  EXPECT_EQ(o.at<cv::Vec3b>(3, 3), cv::Vec3b(50, 50, 50));   // background blended
  EXPECT_EQ(o.at<cv::Vec3b>(1, 1), cv::Vec3b(255, 0, 255));  // boundary in full colour
}

}  // namespace
}  // namespace mspipe::segmentation

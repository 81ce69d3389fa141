// Dataset readers on the real data in ../shared/data.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "euroc_dataset.hpp"
#include "image_sequence.hpp"
#include "mspipe/error.hpp"
#include "mspipe/io/calibration_yaml.hpp"
#include "mspipe/io/tum.hpp"
#include "rectifier.hpp"
#include "scratch_dir.hpp"
#include "tum_rgbd_dataset.hpp"

using namespace mspipe;
using namespace mspipe::sensors;
namespace fs = std::filesystem;

namespace {
const fs::path kData = MSPIPE_SHARED_DATA;
#define REQUIRE_DATA(sub)       \
  if (!fs::exists(kData / sub)) \
  GTEST_SKIP() << "shared data missing: " << (kData / sub) << " (tests on real data skip without ../shared/data)"

fs::path temp_dir(const std::string& name) { return mspipe::testing::scratch_dir("sensors-" + name); }
}  // namespace

TEST(Euroc, ReadsTheFortyStereoFramesWithTimestampsAndIntrinsics) {
  REQUIRE_DATA("euroc_v101_micro");
  EurocSequence seq(kData / "euroc_v101_micro", {"cam0", "cam1"});
  ASSERT_EQ(seq.size(), 40u);
  const auto& cam0 = seq.cameras()[0].model;
  EXPECT_DOUBLE_EQ(cam0.fx, 458.654);
  EXPECT_DOUBLE_EQ(cam0.fy, 457.296);
  EXPECT_DOUBLE_EQ(cam0.cx, 367.215);
  EXPECT_DOUBLE_EQ(cam0.cy, 248.375);
  EXPECT_EQ(cam0.width, 752);
  EXPECT_EQ(cam0.height, 480);
  ASSERT_EQ(cam0.distortion.size(), 4u);
  EXPECT_DOUBLE_EQ(cam0.distortion[0], -0.28340811);
  auto first = seq.read(0);
  ASSERT_TRUE(first);
  EXPECT_NEAR(first->timestamp, 1403715273.262142976, 1e-6);
  EXPECT_EQ(first->image.cols, 752);
  EXPECT_EQ(first->image.type(), CV_8UC1);
  EXPECT_EQ(first->kind(), Frame::Kind::kStereo);
  // The stereo baseline of the VI-sensor is about 11 cm along the camera's x axis.
  EXPECT_NEAR(first->T_left_right.translation().norm(), 0.110, 0.002);
  EXPECT_GT(first->T_left_right.translation().x(), 0.10);
  std::optional<Frame> last;
  for (std::size_t i = 1; i < seq.size(); ++i) last = seq.read(i);
  ASSERT_TRUE(last);
  EXPECT_NEAR(last->timestamp - first->timestamp, 39 * 0.05, 1e-3);  // 20 Hz
  EXPECT_FALSE(seq.read(40));
}

TEST(Euroc, GroundTruthIsInTheCameraFrameThroughTBS) {
  REQUIRE_DATA("euroc_v101_micro");
  EurocSequence seq(kData / "euroc_v101_micro", {"cam0"});
  const auto gt = seq.groundtruth();
  ASSERT_TRUE(gt);
  const Trajectory body =
      read_tum_trajectory(kData / "euroc_v101_micro/mav0/state_groundtruth_estimate0/groundtruth_tum.txt");
  ASSERT_EQ(gt->poses.size(), body.poses.size());
  const Eigen::Isometry3d T_BS = seq.cameras()[0].T_body_camera;
  for (std::size_t i = 0; i < body.poses.size(); i += 97) {
    // T_WC = T_WB T_BS: the camera centre is the body centre plus R_WB t_BS, and its axes are R_WB R_BS.
    const Eigen::Isometry3d& B = body.poses[i].T_world_camera;
    const Eigen::Isometry3d& C = gt->poses[i].T_world_camera;
    EXPECT_NEAR((C.translation() - (B.translation() + B.linear() * T_BS.translation())).norm(), 0, 1e-9);
    EXPECT_NEAR((C.linear() - B.linear() * T_BS.linear()).norm(), 0, 1e-9);
    // The camera's optical axis (z) is the body's x axis rotated by R_BS, i.e. nearly the body's y... check the
    // published T_BS: camera z maps to body (0.0041, 0.0257, 0.9997).
    EXPECT_NEAR(
        (C.linear().col(2) - B.linear() * Eigen::Vector3d(0.00414029679422, 0.025715529948, 0.999660727178)).norm(), 0,
        1e-9);
  }
}

TEST(Euroc, MissingFolderIsADataError) {
  EXPECT_THROW(EurocSequence("/nonexistent/euroc", {"cam0"}), DataError);
  const fs::path dir = temp_dir("euroc-bad");
  fs::create_directories(dir / "mav0/cam0/data");
  std::ofstream(dir / "mav0/cam0/sensor.yaml")
      << "%YAML:1.0\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n"
         "resolution: [10, 10]\nintrinsics: [1, 1, 5, 5]\n";
  std::ofstream(dir / "mav0/cam0/data.csv") << "#timestamp [ns],filename\n100,a.png\nbanana,b.png\n";
  try {
    EurocSequence seq(dir, {"cam0"});
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("data.csv:3: bad timestamp 'banana'"), std::string::npos) << e.what();
  }
}

TEST(Euroc, GroundTruthOfNonFiniteNumbersOrNoRotationIsADataErrorWithItsLine) {
  // Found by fuzzing: std::stod reads 'nan' and 'inf', and a zero quaternion
  // normalises to nothing; such rows became ground-truth poses of NaN.
  const fs::path dir = temp_dir("euroc-gt");
  fs::create_directories(dir / "mav0/cam0/data");
  fs::create_directories(dir / "mav0/state_groundtruth_estimate0");
  std::ofstream(dir / "mav0/cam0/sensor.yaml")
      << "%YAML:1.0\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n"
         "resolution: [10, 10]\nintrinsics: [1, 1, 5, 5]\n";
  std::ofstream(dir / "mav0/cam0/data.csv") << "#timestamp [ns],filename\n100,a.png\n200,b.png\n";
  for (const auto& [row, says] :
       std::vector<std::pair<std::string, std::string>>{{"150,nan,0,0,1,0,0,0", "column 2 is not finite"},
                                                        {"150,0,0,0,inf,0,0,0", "column 5 is not finite"},
                                                        {"150,0,0,0,0,0,0,0", "quaternion norm 0.000000 is not 1"}}) {
    std::ofstream(dir / "mav0/state_groundtruth_estimate0/data.csv")
        << "#timestamp,p_x,p_y,p_z,q_w,q_x,q_y,q_z\n100,0,0,0,1,0,0,0\n"
        << row << "\n";
    try {
      EurocSequence seq(dir, {"cam0"});
      (void)seq.groundtruth();
      ADD_FAILURE() << "no error for " << row;
    } catch (const DataError& e) {
      EXPECT_EQ(e.line(), 3) << e.what();
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  }
}

TEST(Euroc, ABodyCameraTransformThatIsNoRigidMotionIsADataError) {
  // Found by fuzzing: a T_BS with a 2 on its diagonal made every ground-truth pose a scaling.
  const fs::path dir = temp_dir("euroc-tbs");
  fs::create_directories(dir / "mav0/cam0/data");
  std::ofstream(dir / "mav0/cam0/data.csv") << "#timestamp [ns],filename\n100,a.png\n";
  auto sensor = [&](const std::string& data) {
    std::ofstream(dir / "mav0/cam0/sensor.yaml") << "%YAML:1.0\nT_BS:\n  cols: 4\n  rows: 4\n  data: [" << data
                                                 << "]\nresolution: [10, 10]\nintrinsics: [1, 1, 5, 5]\n";
  };
  for (const auto& [data, says] : std::vector<std::pair<std::string, std::string>>{
           {"1,0,0,0, 0,1,0,0, 0,0,2,0, 0,0,0,1", "its rotation part is not a rotation"},
           {"1,0,0,0, 0,1,0,0, 0,0,-1,0, 0,0,0,1",
            "its rotation part is not a rotation (R^T R differs from I by 0.000000, determinant -1.000000)"},
           {"1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1", "its last row must be 0 0 0 1"}}) {
    sensor(data);
    try {
      EurocSequence seq(dir, {"cam0"});
      ADD_FAILURE() << "no error for " << data;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("sensor.yaml: 'T_BS' is not a rigid transform: " + says), std::string::npos)
          << e.what();
    }
  }
  // Six printed digits are a rotation to 1e-6: read, and made an exact one.
  sensor("0.707107,-0.707107,0,0.1, 0.707107,0.707107,0,0, 0,0,1,0, 0,0,0,1");
  const Eigen::Matrix3d R = read_euroc_camera(dir / "mav0/cam0").T_body_camera.linear();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R(0, 0), 0.707107, 1e-6);
}

TEST(TumRgbd, AssociationTakesBestPairsWithinTolerance) {
  const std::vector<double> rgb{0.00, 0.033, 0.066, 0.100};
  const std::vector<double> depth{0.005, 0.030, 0.031, 0.150};
  const auto pairs = associate_by_time(rgb, depth, 0.02);
  // 0.066 and 0.100 have nothing within 0.02 s; 0.033 takes the nearer 0.031.
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], (std::pair<std::size_t, std::size_t>{0, 0}));
  EXPECT_EQ(pairs[1], (std::pair<std::size_t, std::size_t>{1, 2}));
  // Best pairs first: depth 0.006 goes to rgb 0.010 (0.004 away), not to rgb 0.000 (0.006 away).
  const auto greedy = associate_by_time({0.0, 0.010}, {0.006}, 0.02);
  ASSERT_EQ(greedy.size(), 1u);
  EXPECT_EQ(greedy[0], (std::pair<std::size_t, std::size_t>{1, 0}));
}

TEST(TumRgbd, MalformedListLineIsReportedWithItsLine) {
  const fs::path dir = temp_dir("tum-bad");
  std::ofstream(dir / "rgb.txt") << "# comment\n1.0 rgb/1.png\n2.0\n";
  try {
    read_timed_list(dir / "rgb.txt");
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.line(), 3);
  }
  // "12abc" is no timestamp (it used to read as 12 followed by the file name "abc").
  std::ofstream(dir / "rgb.txt") << "1.0 rgb/1.png\n12abc rgb/2.png\n";
  try {
    read_timed_list(dir / "rgb.txt");
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(std::string(e.what()).find("the timestamp '12abc' is not a number"), std::string::npos) << e.what();
  }
  // Time going back is reported at its line; an empty rgb.txt is blamed on itself, not on depth.txt.
  std::ofstream(dir / "rgb.txt") << "# t file\n2.0 rgb/1.png\n1.0 rgb/2.png\n";
  std::ofstream(dir / "depth.txt") << "2.0 depth/1.png\n";
  try {
    TumRgbdSequence seq(dir, {});
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), (dir / "rgb.txt").string());
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("must not decrease"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "rgb.txt") << "# nothing yet\n";
  try {
    TumRgbdSequence seq(dir, {});
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), (dir / "rgb.txt").string());
    EXPECT_NE(std::string(e.what()).find("lists no frames"), std::string::npos) << e.what();
  }
}

TEST(Images, FolderAndGlobWithNaturalOrderAndNameTimestamps) {
  REQUIRE_DATA("euroc_v101_micro");
  ImageSequenceOptions o;
  o.left = (kData / "euroc_v101_micro/mav0/cam0/data/*.png").string();
  o.right = (kData / "euroc_v101_micro/mav0/cam1/data").string();
  o.timestamps = "names";
  ImageSequence seq(o);
  ASSERT_EQ(seq.size(), 40u);
  auto f = seq.read(0);
  ASSERT_TRUE(f);
  EXPECT_NEAR(f->timestamp, 1403715273.262142976, 1e-6);
  EXPECT_FALSE(f->right.empty());
  o.left = (kData / "euroc_v101_micro/mav0/cam0/data/*.jpg").string();
  EXPECT_THROW(ImageSequence{o}, DataError);
}

TEST(Calibration, ReadsOpenCvSampleIntrinsicsAndUndistorts) {
  REQUIRE_DATA("calib/opencv_stereo_chessboard");
  const Calibration cal = read_calibration_file(kData / "calib/opencv_stereo_chessboard/left_intrinsics.yml");
  ASSERT_EQ(cal.cameras.size(), 1u);
  EXPECT_NEAR(cal.cameras[0].fx, 535.9157, 1e-3);
  EXPECT_EQ(cal.cameras[0].distortion.size(), 5u);
  // Round trip through our writer.
  const fs::path out = temp_dir("calib") / "cal.yaml";
  write_calibration_file(out, cal);
  const Calibration again = read_calibration_file(out);
  EXPECT_DOUBLE_EQ(again.cameras[0].cx, cal.cameras[0].cx);
  EXPECT_EQ(again.cameras[0].distortion, cal.cameras[0].distortion);
  // Undistortion keeps the size, drops the distortion model, moves pixels.
  Rectifier r(cal.cameras[0]);
  Frame f;
  f.image = cv::imread((kData / "calib/opencv_stereo_chessboard/left01.jpg").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(f.image.empty());
  const Frame u = r.apply(f);
  EXPECT_EQ(u.image.size(), f.image.size());
  EXPECT_TRUE(u.camera.distortion.empty());
  EXPECT_GT(cv::norm(u.image, f.image, cv::NORM_L1), 0.0);
  EXPECT_THROW(read_calibration_file(kData / "images/templ.png"), DataError);
}

TEST(Calibration, YamlIsReadByYamlCppAndWhatOpenCvCannotHoldIsRefusedWithItsLine) {
  // OpenCV 4.6's YAML parser died of SIGSEGV on fuzzed calibration and EuRoC
  // files: YAML reaches OpenCV only as the JSON yaml-cpp's tree is written to.
  const fs::path file = temp_dir("calib-yamlcpp") / "cal.yaml";
  const std::string camera =
      "image_width: 640\nimage_height: 480\nK_left: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500.5, 0., 320., 0, 501.25e0, 240., 0., 0., 1. ]\n";
  auto refused = [&](const std::string& text, int line, const std::string& says) {
    std::ofstream(file) << text;
    try {
      read_calibration_file(file);
      ADD_FAILURE() << "no error for: " << text;
    } catch (const DataError& e) {
      EXPECT_EQ(e.file(), file.string());
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  // Numbers come through exactly, integers or not; the tag-less matrix too; a key without value is absent.
  std::ofstream(file) << "%YAML:1.0\n---\n"
                      << camera << "rms_px: 0.125\nnote:\nname: \"a \\\"quoted\\\" text\"\nCamera.fps: 30\n";
  Calibration cal = read_calibration_file(file);
  ASSERT_EQ(cal.cameras.size(), 1u);
  EXPECT_EQ(cal.cameras[0].fx, 500.5);
  EXPECT_EQ(cal.cameras[0].fy, 501.25);
  EXPECT_EQ(cal.cameras[0].cx, 320.0);
  EXPECT_EQ(cal.errors.at("rms_px"), 0.125);
  EXPECT_EQ(cal.errors.count("note"), 0u);
  EXPECT_EQ(cal.errors.at("Camera.fps"), 30.0);  // dotted keys, as in ORB-SLAM's settings files
  // JSON, which OpenCV also writes, is read the same way.
  std::ofstream(file) << "{\"image_width\": 640, \"image_height\": 480, \"K_left\": {\"type_id\": \"opencv-matrix\", "
                         "\"rows\": 3, \"cols\": 3, \"dt\": \"d\", \"data\": [500, 0, 320, 0, 500, 240, 0, 0, 1]}}\n";
  EXPECT_EQ(read_calibration_file(file).cameras.at(0).cy, 240.0);
  refused("%YAML:1.0\n" + camera + "image_width: 800\n", 9, "key 'image_width' appears twice (first at line 2)");
  refused("%YAML:1.0\n" + camera + "rms_px: .nan\n", 9, "'.nan' is not a finite number");
  refused("%YAML:1.0\n" + camera + "rms_px: 1e999\n", 9, "beyond a double's range");
  refused("%YAML:1.0\n" + camera + "name: \"a\\x01b\"\n", 9, "a control character");
  refused("%YAML:1.0\nimage_width: 640\n  bad indent: 1\n", 3, "not valid YAML");
  refused("%YAML:1.0\nimage_width: 640\nx: " + std::string(70, '[') + std::string(70, ']') + "\n", 3,
          "nested more than 64");
  refused("%YAML:1.0\n- 1\n- 2\n", 2, "its top level is a list");
  // A few aliases of aliases would be gigabytes of values.
  std::string laughs = "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n";
  for (char c = 'b'; c <= 'j'; ++c)
    laughs += std::string(1, c) + ": &" + c + " [*" + char(c - 1) + ", *" + char(c - 1) + ", *" + char(c - 1) + ", *" +
              char(c - 1) + ", *" + char(c - 1) + ", *" + char(c - 1) + ", *" + char(c - 1) + ", *" + char(c - 1) +
              ", *" + char(c - 1) + ", *" + char(c - 1) + "]\n";
  std::ofstream(file) << laughs;
  try {
    read_calibration_file(file);
    ADD_FAILURE() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("MB of values"), std::string::npos) << e.what();
  }
}

TEST(Calibration, AKeyStartingWithAColonIsADataErrorWithItsLine) {
  // Found by fuzzing: OpenCV's YAML parser threw std::length_error (it steps
  // back from the ':' past the start of an empty key) and the run died. YAML
  // is now parsed by yaml-cpp; a key OpenCV could not hold is refused there.
  const fs::path file = temp_dir("calib-colon") / "cal.yaml";
  std::ofstream(file)
      << "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ndistortion_coefficients: !!opencv-matrix\n"
         "   rows: 1\n   :ols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n";
  try {
    read_calibration_file(file);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), file.string());
    EXPECT_EQ(e.line(), 7);
    EXPECT_NE(std::string(e.what()).find("key ':ols' is not a name OpenCV reads"), std::string::npos) << e.what();
  }
  // In a flow map too; a ':' inside a quoted string or a value is no key.
  std::ofstream(file) << "%YAML:1.0\nimage_width: 640\nm: { a: 1, :b: 2 }\n";
  EXPECT_THROW(read_calibration_file(file), DataError);
  std::ofstream(file) << "%YAML:1.0\nT: { a: \", :b\", c: 1 }\nnote: \"x, :y\"\nrms_px: 0.5\n";
  EXPECT_DOUBLE_EQ(read_calibration_file(file).errors.at("rms_px"), 0.5);
  // 'rows: x' is 2147483647 rows to OpenCV (64 GB allocated, found by fuzzing); a named transform too.
  for (const std::string key : {"D_left", "handeye_left"}) {
    std::ofstream(file) << "%YAML:1.0\nimage_width: 640\nimage_height: 480\nK_left: !!opencv-matrix\n   rows: 3\n"
                           "   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
                        << key
                        << ": !!opencv-matrix\n   rows: x 1\n   cols: 4\n   dt: d\n   data: [ 0., 0., 0., 0. ]\n";
    try {
      read_calibration_file(file);
      FAIL() << "no error for " << key;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("key '" + key + "': rows must be an integer"), std::string::npos)
          << e.what();
    }
  }
}

// Found by fuzzing: a file whose top level is a list or a single value made
// OpenCV assert (cv::Exception, exit 1) at the first key looked up.
TEST(Calibration, ATopLevelThatIsNotAMapIsADataError) {
  const fs::path file = temp_dir("calib-seq") / "cal.yaml";
  std::ofstream(file) << "%YAML:1.0\n---\n- 1\n- 2\n";
  try {
    read_calibration_file(file);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("its top level is a list, not keys and values"), std::string::npos)
        << e.what();
  }
  std::ofstream(file) << "%YAML:1.0\n--- 42\n";  // OpenCV's parser refuses this one itself
  EXPECT_THROW(read_calibration_file(file), DataError);
}

TEST(Calibration, AMatrixOfTextsOrAKeyOfTheWrongKindIsADataError) {
  // Found by fuzzing: OpenCV threw from `node >> vector<double>` on a list of texts, and the reader let it escape.
  const fs::path file = temp_dir("calib-texts") / "cal.yaml";
  std::ofstream(file) << "image_width: 640\nimage_height: 480\nK_left: [500, 0, 320, 0, 500, \"x\", 0, 0, 1]\n";
  try {
    read_calibration_file(file);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'K_left' is a list of something other than numbers"), std::string::npos)
        << e.what();
  }
  std::ofstream(file) << "image_width: 640\nimage_height: 480\ndistortion_model: [1, 2]\n"
                         "K_left: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n";
  EXPECT_THROW(read_calibration_file(file), DataError);
}

TEST(TumRgbd, MetadataKeyStartingWithAColonIsADataError) {
  const fs::path dir = temp_dir("tum-colon");
  std::ofstream(dir / "rgb.txt") << "1.0 rgb/1.png\n";
  std::ofstream(dir / "depth.txt") << "1.0 depth/1.png\n";
  std::ofstream(dir / "metadata.yaml") << "%YAML:1.0\n---\nframes: 1\ncamera:\n   width: 64\n   :fy: 50.\n";
  try {
    TumRgbdSequence seq(dir, {});
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), (dir / "metadata.yaml").string());
    EXPECT_EQ(e.line(), 6);
  }
}

TEST(TumRgbd, RealRgbdFramesThroughTumLists) {
  // slambook's 5 real RGB-D frames (16-bit depth, scale 1000) listed in TUM files.
  REQUIRE_DATA("slambook/rgbd_5frames");
  const fs::path src = kData / "slambook/rgbd_5frames";
  const fs::path dir = temp_dir("tum-real");
  {
    std::ofstream rgb(dir / "rgb.txt"), depth(dir / "depth.txt");
    rgb << "# timestamp filename\n";
    for (int i = 1; i <= 5; ++i) {
      rgb << i << ".000 " << (src / "color" / (std::to_string(i) + ".png")).string() << "\n";
      depth << i << ".004 " << (src / "depth" / (std::to_string(i) + ".pgm")).string() << "\n";
    }
  }
  TumRgbdOptions o;
  o.depth_scale = 1000.0;
  CameraModel k;
  k.fx = 518.0;
  k.fy = 519.0;
  k.cx = 325.5;
  k.cy = 253.5;
  o.camera = k;
  TumRgbdSequence seq(dir, o);
  ASSERT_EQ(seq.size(), 5u);
  const auto f = seq.read(0);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->kind(), Frame::Kind::kRgbd);
  EXPECT_EQ(f->depth.type(), CV_32FC1);
  EXPECT_EQ(f->camera.width, 640);
  // An indoor scene: valid depths between 0.3 m and 10 m, median about a metre or two.
  std::vector<float> valid;
  for (auto it = f->depth.begin<float>(); it != f->depth.end<float>(); ++it)
    if (*it > 0) valid.push_back(*it);
  ASSERT_GT(valid.size(), f->depth.total() / 2);
  std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
  EXPECT_GT(valid[valid.size() / 2], 0.5f);
  EXPECT_LT(valid[valid.size() / 2], 5.0f);
  // Associated within the tolerance (4 ms apart); a tighter tolerance keeps nothing.
  o.max_difference = 0.001;
  EXPECT_THROW(TumRgbdSequence(dir, o), DataError);
  o.max_difference = 0.02;
  // depth: none replays the colour images alone.
  o.depth = TumDepth::kNone;
  const auto colour_only = TumRgbdSequence(dir, o).read(0);
  ASSERT_TRUE(colour_only);
  EXPECT_EQ(colour_only->kind(), Frame::Kind::kMono);
  // Without depth.txt a TUM folder is refused (it would run RGB-only without a word), unless depth: none.
  fs::remove(dir / "depth.txt");
  o.depth = TumDepth::kAuto;
  try {
    TumRgbdSequence missing(dir, o);
    ADD_FAILURE() << "a TUM folder without depth.txt was accepted";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), (dir / "depth.txt").string());
    EXPECT_NE(std::string(e.what()).find("set depth: none"), std::string::npos) << e.what();
  }
  o.depth = TumDepth::kNone;
  EXPECT_EQ(TumRgbdSequence(dir, o).size(), 5u);
}

// calibration.tof_rgb_extrinsics: the stage adapter over calibrate_tof_rgb() (tof_rgb_extrinsics.hpp).
#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>

#include "mspipe/artifact.hpp"
#include "mspipe/payloads/calibration.hpp"
#include "mspipe/payloads/transform.hpp"
#include "mspipe/plugin.hpp"
#include "tof_rgb_extrinsics.hpp"

namespace mspipe::calibration {
namespace {

std::vector<std::filesystem::path> list_images(const std::string& folder) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(folder, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff")
      files.push_back(e.path());
  }
  if (ec) throw DataError(folder, "cannot list the folder: " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

std::string numbers(const std::vector<double>& n) {
  std::ostringstream ss;
  ss.precision(10);
  ss << "[";
  for (std::size_t i = 0; i < n.size(); ++i) ss << (i ? ", " : "") << n[i];
  ss << "]";
  return ss.str();
}

class TofRgbExtrinsicsStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("calibration.tof_rgb_extrinsics",
                     "ToF-to-left and ToF-to-right extrinsics from checkerboard views (two stereo calibrations)")
        .description(
            "Thesis section 2.9.1: the ToF amplitude images and the left and right colour images of the same "
            "checkerboard (the three folders sorted by name, paired by position); cv::stereoCalibrate with fixed "
            "intrinsics for ToF-left and ToF-right. Emits T_left_tof and T_right_tof (square_size's unit, metres "
            "for sensors.tof_stereo_fusion); writes extrinsics_file with tof_to_left / tof_to_right as x y z "
            "roll pitch yaw (deg) and as 16 numbers, ready for tof_stereo_fusion's tof_to_left. Metrics "
            "rms_left_px, rms_right_px, views_left, views_right.")
        .output<Transform>("tof_to_left", "T_left_tof")
        .output<Transform>("tof_to_right", "T_right_tof")
        .output<Calibration>("calibration", "transforms left_tof and right_tof")
        .param(ParamSpec::path("tof_images").help("folder of ToF amplitude / IR images"))
        .param(ParamSpec::path("left_images").help("folder of left colour images"))
        .param(ParamSpec::path("right_images").help("folder of right colour images"))
        .param(ParamSpec::path("tof_camera").help("ToF intrinsics (camera_matrix / K_left ...)"))
        .param(ParamSpec::path("left_camera").help("left intrinsics"))
        .param(ParamSpec::path("right_camera").help("right intrinsics"))
        .param(ParamSpec::integers("inner_corners", {9, 6}).length(2, 2).min(2).help("columns rows"))
        .param(ParamSpec::real("square_size", 0.002).greater_than(0).unit("m").help("checkerboard square"))
        .param(ParamSpec::artifact("extrinsics_file", "tof_rgb_extrinsics.yaml").help("artifact"));
  }

  void configure(const Params& p) override {
    for (const char* key : {"tof_images", "left_images", "right_images"}) folders_.push_back(p.path(key));
    for (const char* key : {"tof_camera", "left_camera", "right_camera"}) {
      try {
        cameras_.push_back(read_camera_intrinsics(p.path(key)));
      } catch (const std::exception& e) {
        throw DataError(p.path(key), e.what());
      }
    }
    board_.inner_corners =
        cv::Size(static_cast<int>(p.integers("inner_corners")[0]), static_cast<int>(p.integers("inner_corners")[1]));
    board_.square_size = p.real("square_size");
    file_ = p.text("extrinsics_file");
    context().expect_items(1);
  }

  Flow process(const Inputs&, Outputs& out) override {
    if (done_) return Flow::kEndOfStream;
    done_ = true;
    auto& ctx = context();
    std::vector<std::vector<cv::Mat>> images(3);
    std::vector<std::string> names;
    for (int k = 0; k < 3; ++k) {
      for (const auto& f : list_images(folders_[k])) {
        cv::Mat m = cv::imread(f.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
        if (m.empty()) throw DataError(f.string(), "cannot read the image");
        images[k].push_back(m);
        if (k == 0) names.push_back(f.filename().string());
      }
    }
    if (images[0].size() != images[1].size() || images[0].size() != images[2].size())
      throw DataError(folders_[0], std::to_string(images[0].size()) + " ToF, " + std::to_string(images[1].size()) +
                                       " left and " + std::to_string(images[2].size()) +
                                       " right images: the folders must pair up");
    TofRgbExtrinsics r;
    try {
      r = calibrate_tof_rgb(images[0], images[1], images[2], cameras_[0], cameras_[1], cameras_[2], board_, names);
    } catch (const std::invalid_argument& e) {
      throw DataError(folders_[0], e.what());
    }
    for (const auto& s : r.left.skipped) ctx.warn(s + ": board not found in the ToF or left image; skipped");
    for (const auto& s : r.right.skipped) ctx.warn(s + ": board not found in the ToF or right image; skipped");
    ctx.metric("rms_left_px", r.left.rms_px);
    ctx.metric("rms_right_px", r.right.rms_px);
    ctx.metric("views_left", r.left.views_used);
    ctx.metric("views_right", r.right.views_used);
    AtomicFile f(ctx.artifact_path(file_));
    f.stream() << "# T_colour_tof maps ToF coordinates to the colour camera (metres); pose: x y z roll pitch yaw "
                  "(deg), R = Rz(yaw) Ry(pitch) Rx(roll), as sensors.tof_stereo_fusion's tof_to_left\n"
               << "tof_to_left: " << numbers(pose_numbers(r.left.T_colour_tof)) << "\n"
               << "tof_to_right: " << numbers(pose_numbers(r.right.T_colour_tof)) << "\n"
               << "T_left_tof: " << numbers(matrix_numbers(r.left.T_colour_tof)) << "\n"
               << "T_right_tof: " << numbers(matrix_numbers(r.right.T_colour_tof)) << "\n"
               << "rms_left_px: " << r.left.rms_px << "\nrms_right_px: " << r.right.rms_px << "\n";
    f.commit();
    auto transform = [](const PairExtrinsics& e, const char* to) {
      Transform T;
      T.T_to_from = e.T_colour_tof;
      T.from_frame = "tof";
      T.to_frame = to;
      T.rmse = e.rms_px;
      return T;
    };
    out.emit("tof_to_left", transform(r.left, "left"), 0.0);
    out.emit("tof_to_right", transform(r.right, "right"), 0.0);
    Calibration c;
    c.transforms["left_tof"] = r.left.T_colour_tof;
    c.transforms["right_tof"] = r.right.T_colour_tof;
    c.errors["rms_left_px"] = r.left.rms_px;
    c.errors["rms_right_px"] = r.right.rms_px;
    out.emit("calibration", std::move(c), 0.0);
    return Flow::kContinue;
  }

 private:
  std::vector<std::string> folders_;
  std::vector<CameraIntrinsics> cameras_;
  CheckerboardSpec board_;
  std::string file_;
  bool done_ = false;
};

}  // namespace
}  // namespace mspipe::calibration

MSPIPE_STAGE(mspipe::calibration::TofRgbExtrinsicsStage)

// calibration.dotgrid: intrinsic and stereo calibration from dot-grid views
// (stage adapter over dotgrid_detection.hpp and camera_calibration.hpp).
#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calibration_files.hpp"
#include "camera_calibration.hpp"
#include "dotgrid_detection.hpp"
#include "mspipe/artifact.hpp"
#include "mspipe/io/calibration_yaml.hpp"
#include "mspipe/payloads/calibration.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe::calibration {
namespace {

namespace fs = std::filesystem;

Eigen::Isometry3d board_to_camera(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R(r, c);
    T.translation()(r) = tvec[r];
  }
  return T;
}

class DotGridStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("calibration.dotgrid", "Intrinsic and stereo calibration from dot-grid views (laparoscopes)")
        .description(
            "Finds the dots with cv::SimpleBlobDetector (area, circularity, convexity, inertia filters; thesis "
            "section 2.9.2) on a downscaled image, refines each centre at full resolution, indexes the grid from "
            "the four large fiducial dots (homography) and grows the indexing dot by dot, so partial and strongly "
            "distorted views work. Calibrates each camera from its views, the stereo pair from the dots seen in "
            "both images of a pair. Reads 'left' and 'right' (folders or globs, paired in view-number order) at "
            "end of stream. Metrics: <node>.rms_left_px, .rms_right_px, .rms_stereo_px, .baseline_mm, "
            ".view.<file>.dots, .view.<file>.rms_px; with reference_left/right (3x3 text intrinsics): "
            ".ref_{fx,fy,cx,cy}_{left,right}_diff_pct. Emits the calibration and the left camera's pose in the "
            "board frame for each usable view (timestamp = the view number), for calibration.handeye.")
        .output<Calibration>("calibration", "both cameras, stereo extrinsics, RMS errors")
        .output<Trajectory>("board_poses", "left camera in the board frame per view (timestamp: view number)")
        .param(ParamSpec::path("left").help("folder or glob of the left images"))
        .param(ParamSpec::path("right").optional().help("folder or glob of the right images"))
        .param(ParamSpec::integer("rows", 18).min(3).help("dot rows"))
        .param(ParamSpec::integer("cols", 25).min(3).help("dot columns"))
        .param(ParamSpec::real("spacing", 5.0).greater_than(0).unit("mm").help("dot spacing"))
        .param(ParamSpec::integers("fiducials", {133, 141, 308, 316})
                   .length(4, 4)
                   .min(0)
                   .help("row-major indexes of the large dots: top-left, top-right, bottom-left, bottom-right"))
        .param(ParamSpec::real("detect_scale", 0.5).range(0.1, 1).help("image scale for blob detection"))
        .param(ParamSpec::real("min_area_px", 30).greater_than(0).help("blob area bounds at detection scale"))
        .param(ParamSpec::real("max_area_px", 20000).greater_than(0))
        .param(ParamSpec::real("min_circularity", 0.6).range(0, 1))
        .param(ParamSpec::integer("blob_color", 0).range(0, 255).help("0: dark dots, 255: light dots"))
        .param(ParamSpec::integer("min_dots", 20).min(4).help("fewer indexed dots: the view is skipped"))
        .param(ParamSpec::integer("min_views", 3).min(2).help("usable views needed per camera"))
        .param(ParamSpec::flag("fix_k3", false).help("estimate k1 k2 p1 p2 only"))
        .param(ParamSpec::path("reference_left").optional().help("reference left intrinsics (3x3 text)"))
        .param(ParamSpec::path("reference_right").optional().help("reference right intrinsics (3x3 text)"))
        .param(ParamSpec::real("max_rms_px").optional().min(0).unit("px").help("quality gate on every RMS"))
        .param(ParamSpec::artifact("calibration_file", "cameras.yaml").help("artifact: the calibration YAML"));
  }

  void configure(const Params& p) override {
    const std::string& node = context().node_name();
    dots_.rows = static_cast<int>(p.integer("rows"));
    dots_.cols = static_cast<int>(p.integer("cols"));
    dots_.spacing = p.real("spacing");
    dots_.fiducials.clear();
    for (auto f : p.integers("fiducials")) dots_.fiducials.push_back(static_cast<int>(f));
    dots_.detect_scale = p.real("detect_scale");
    dots_.min_area_px = p.real("min_area_px");
    dots_.max_area_px = p.real("max_area_px");
    dots_.min_circularity = p.real("min_circularity");
    dots_.blob_color = static_cast<int>(p.integer("blob_color"));
    dots_.min_dots = static_cast<int>(p.integer("min_dots"));
    if (const auto problem = dots_.validate(); !problem.empty()) throw ConfigError(node + ": " + problem);
    options_.min_views = static_cast<int>(p.integer("min_views"));
    options_.min_points_per_view = dots_.min_dots;
    options_.fix_k3 = p.flag("fix_k3");
    if (const auto problem = options_.validate(); !problem.empty()) throw ConfigError(node + ": " + problem);
    left_files_ = list_files(p.path("left"));
    if (p.has("right")) {
      right_files_ = list_files(p.path("right"));
      if (right_files_.size() != left_files_.size()) {
        throw ConfigError(node + ": " + std::to_string(left_files_.size()) + " left images but " +
                          std::to_string(right_files_.size()) + " right images");
      }
    }
    if (p.has("reference_left")) reference_left_ = p.path("reference_left");
    if (p.has("reference_right")) reference_right_ = p.path("reference_right");
    if (p.has("max_rms_px")) max_rms_px_ = p.real("max_rms_px");
    calibration_file_ = p.text("calibration_file");
  }

  Flow process(const Inputs&, Outputs&) override { return Flow::kEndOfStream; }

  void finish(Outputs& out) override {
    auto& ctx = context();
    std::vector<DotGridDetection> left = detect_all(left_files_), right = detect_all(right_files_);
    const CameraCalibrationResult l = mono(left, left_files_, "left");
    ctx.metric("rms_left_px", l.rms_px);
    gate(l.rms_px, "left RMS");
    if (!reference_left_.empty()) compare(l, reference_left_, "left");
    Calibration calibration;
    calibration.cameras = {l.model()};
    calibration.errors["rms_left_px"] = l.rms_px;
    if (!right_files_.empty()) {
      const CameraCalibrationResult r = mono(right, right_files_, "right");
      ctx.metric("rms_right_px", r.rms_px);
      gate(r.rms_px, "right RMS");
      if (!reference_right_.empty()) compare(r, reference_right_, "right");
      ObjectViews object;
      ImageViews lp, rp;
      for (std::size_t i = 0; i < left.size(); ++i) {
        if (!left[i].found || !right[i].found) continue;
        std::vector<cv::Point3f> o;
        std::vector<cv::Point2f> a, b;
        common_dots(left[i], right[i], o, a, b);
        if (static_cast<int>(o.size()) < dots_.min_dots) continue;
        object.push_back(o);
        lp.push_back(a);
        rp.push_back(b);
      }
      StereoCalibrationResult s;
      try {
        s = calibrate_stereo(object, lp, rp, l, r, options_);
      } catch (const CalibrationInputError& e) {
        throw DataError(left_files_.front().parent_path().string(), std::string("stereo: ") + e.what());
      }
      ctx.metric("rms_stereo_px", s.rms_px);
      ctx.metric("views_stereo", static_cast<double>(object.size()));
      ctx.metric("baseline_mm", cv::norm(s.T));
      cv::Vec3d rvec;
      cv::Rodrigues(s.R, rvec);
      ctx.metric("stereo_rotation_deg", cv::norm(rvec) * 180.0 / M_PI);
      gate(s.rms_px, "stereo RMS");
      calibration = s.to_calibration();
    }
    // The left camera's pose in the board frame for each usable left view.
    Trajectory poses;
    poses.world_frame = "board";
    std::size_t k = 0;
    for (std::size_t i = 0; i < left.size(); ++i) {
      if (!left[i].found) continue;
      const auto n = view_number(left_files_[i]);
      poses.poses.push_back(
          {static_cast<double>(n ? *n : static_cast<long>(i)), board_to_camera(l.rvecs[k], l.tvecs[k]).inverse()});
      ++k;
    }
    write_calibration_file(ctx.artifact_path(calibration_file_), calibration);
    out.emit("calibration", std::move(calibration));
    out.emit("board_poses", std::move(poses));
  }

 private:
  std::vector<DotGridDetection> detect_all(const std::vector<fs::path>& files) {
    std::vector<DotGridDetection> result;
    for (const auto& f : files) {
      const cv::Mat image = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
      if (image.empty()) throw DataError(f.string(), "cannot read the image");
      if (size_.area() == 0) size_ = image.size();
      if (image.size() != size_) throw DataError(f.string(), "image size differs from the first view's");
      result.push_back(detect_dotgrid(image, dots_));
      const auto& d = result.back();
      context().metric("view." + f.filename().string() + ".dots", static_cast<double>(d.ids.size()));
      if (!d.found) context().warn(f.filename().string() + ": dot grid not found (" + d.reason + "), view skipped");
    }
    return result;
  }

  CameraCalibrationResult mono(const std::vector<DotGridDetection>& views, const std::vector<fs::path>& files,
                               const char* side) {
    ObjectViews object;
    ImageViews image;
    std::vector<std::string> names;
    for (std::size_t i = 0; i < views.size(); ++i) {
      if (!views[i].found) continue;
      object.push_back(views[i].object);
      image.push_back(views[i].image);
      names.push_back(files[i].filename().string());
    }
    try {
      auto r = calibrate_camera(object, image, size_, options_);
      for (std::size_t i = 0; i < names.size(); ++i)
        context().metric("view." + names[i] + ".rms_px", r.per_view_rms_px[i]);
      context().metric(std::string("views_") + side, static_cast<double>(names.size()));
      return r;
    } catch (const CalibrationInputError& e) {
      throw DataError(files.front().parent_path().string(), std::string(side) + " camera: " + e.what());
    }
  }

  void compare(const CameraCalibrationResult& r, const std::string& file, const std::string& side) {
    const Eigen::MatrixXd K = read_text_matrix(file, 3, 3);
    const std::pair<const char*, std::pair<int, int>> entries[] = {
        {"fx", {0, 0}}, {"fy", {1, 1}}, {"cx", {0, 2}}, {"cy", {1, 2}}};
    for (const auto& [name, rc] : entries) {
      const double ref = K(rc.first, rc.second);
      context().metric(std::string("ref_") + name + "_" + side + "_diff_pct",
                       100.0 * (r.K(rc.first, rc.second) - ref) / ref);
    }
  }

  void gate(double rms, const std::string& what) {
    if (max_rms_px_ < 0 || rms <= max_rms_px_) return;
    std::ostringstream ss;
    ss << what << " " << rms << " px above max_rms_px = " << max_rms_px_;
    context().fail_quality_gate(ss.str());
  }

  DotGridOptions dots_;
  CameraCalibrationOptions options_;
  std::vector<fs::path> left_files_, right_files_;
  std::string reference_left_, reference_right_;
  double max_rms_px_ = -1;
  std::string calibration_file_;
  cv::Size size_;
};

}  // namespace
}  // namespace mspipe::calibration

MSPIPE_STAGE(mspipe::calibration::DotGridStage)

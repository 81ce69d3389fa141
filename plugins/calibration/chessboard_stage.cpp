// calibration.chessboard: mono and stereo Zhang calibration from chessboard views
// (stage adapter over chessboard_detection.hpp and camera_calibration.hpp).
#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calibration_files.hpp"
#include "camera_calibration.hpp"
#include "chessboard_detection.hpp"
#include "mspipe/artifact.hpp"
#include "mspipe/io/calibration_yaml.hpp"
#include "mspipe/io/opencv_storage.hpp"
#include "mspipe/payloads/calibration.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe::calibration {
namespace {

namespace fs = std::filesystem;

std::string stem_of(const std::string& source, std::size_t index, const char* side) {
  if (!source.empty()) return fs::path(source).stem().string();
  return std::string(side) + std::to_string(index);
}

struct View {
  std::string name;  // for warnings and per-view metrics
  bool found = false;
  std::vector<cv::Point2f> corners;
};

class ChessboardStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("calibration.chessboard", "Mono and stereo Zhang calibration from chessboard views")
        .description(
            "Detects the inner corners (cv::findChessboardCorners + cv::cornerSubPix) in each view, calibrates "
            "the left camera, the right camera and the stereo pair (cv::calibrateCamera, cv::stereoCalibrate with "
            "the mono intrinsics), and rectifies (cv::stereoRectify). Views come from the 'frames' input (stereo "
            "frames: both images) or, when it is unconnected, from the 'left' (and 'right') folders or globs, read "
            "at end of stream. Views without a whole board are skipped with a warning naming the file; too few "
            "usable views is a DataError. Metrics: <node>.rms_left_px, .rms_right_px, .rms_stereo_px, "
            ".views_used, per view .view.<name>.rms_px; with 'reference' (an OpenCV YAML with camera_matrix): "
            ".ref_fx_diff_pct, .ref_fy_diff_pct, .ref_cx_diff_pct, .ref_cy_diff_pct. Writes calibration_file "
            "(K_left, D_left, K_right, D_right, R, T, errors), rectification.yaml (R1 R2 P1 P2 Q) and "
            "per_view_errors.csv. The max_* parameters are quality gates (exit 3).")
        .input<Frame>("frames", "mono or stereo frames showing the board", kPortOptional)
        .output<Calibration>("calibration", "cameras, stereo extrinsics and RMS errors (at end of stream)")
        .param(ParamSpec::path("left").optional().help("folder or glob of the left (or only) images"))
        .param(ParamSpec::path("right").optional().help("folder or glob of the right images, paired in order"))
        .param(ParamSpec::integer("pattern_cols", 9).min(2).help("inner corners per row"))
        .param(ParamSpec::integer("pattern_rows", 6).min(2).help("inner corners per column"))
        .param(ParamSpec::real("square_size", 1.0).greater_than(0).help("square side (unit of T)"))
        .param(ParamSpec::integer("min_views", 3).min(2).help("usable views needed"))
        .param(ParamSpec::flag("fix_k3", false).help("estimate k1 k2 p1 p2 only"))
        .param(ParamSpec::flag("zero_tangential", false).help("no tangential distortion"))
        .param(ParamSpec::flag("stereo_refine_intrinsics", false).help("refine intrinsics in the stereo solve"))
        .param(ParamSpec::path("reference").optional().help("reference intrinsics (OpenCV YAML, camera_matrix)"))
        .param(ParamSpec::real("max_rms_left_px").optional().min(0).unit("px").help("quality gate"))
        .param(ParamSpec::real("max_rms_right_px").optional().min(0).unit("px").help("quality gate"))
        .param(ParamSpec::real("max_rms_stereo_px").optional().min(0).unit("px").help("quality gate"))
        .param(ParamSpec::real("max_ref_diff_pct")
                   .optional()
                   .min(0)
                   .unit("%")
                   .help("quality gate on each reference difference"))
        .param(ParamSpec::artifact("calibration_file", "calibration.yaml").help("artifact: the calibration YAML"));
  }

  void configure(const Params& p) override {
    pattern_ = cv::Size(static_cast<int>(p.integer("pattern_cols")), static_cast<int>(p.integer("pattern_rows")));
    square_ = p.real("square_size");
    options_.min_views = static_cast<int>(p.integer("min_views"));
    options_.min_points_per_view = 4;
    options_.fix_k3 = p.flag("fix_k3");
    options_.zero_tangential = p.flag("zero_tangential");
    options_.stereo_refine_intrinsics = p.flag("stereo_refine_intrinsics");
    if (const auto problem = options_.validate(); !problem.empty()) throw ConfigError(problem);
    if (p.has("left")) left_files_ = list_files(p.path("left"));
    if (p.has("right")) {
      if (!p.has("left")) throw ConfigError("'right' is set but 'left' is not");
      right_files_ = list_files(p.path("right"));
      // The data, not the pipeline, is wrong: a folder with views missing on one side (exit 65).
      if (right_files_.size() != left_files_.size()) {
        throw DataError(p.path("right"), std::to_string(left_files_.size()) + " left images (" + p.path("left") +
                                             ") but " + std::to_string(right_files_.size()) +
                                             " right images: stereo views come in pairs");
      }
    }
    if (p.has("reference")) reference_ = p.path("reference");
    for (const char* gate : {"max_rms_left_px", "max_rms_right_px", "max_rms_stereo_px", "max_ref_diff_pct"}) {
      if (p.has(gate)) gates_[gate] = p.real(gate);
    }
    calibration_file_ = p.text("calibration_file");
  }

  Flow process(const Inputs& in, Outputs&) override {
    const auto frame = in.get<Frame>("frames");
    if (!frame) return Flow::kContinue;
    from_frames_ = true;
    add_view(frame->image, stem_of(frame->source, frame->index, "left"), left_);
    if (!frame->right.empty()) add_view(frame->right, stem_of(frame->source, frame->index, "right") + "_right", right_);
    return Flow::kContinue;
  }

  void finish(Outputs& out) override {
    auto& ctx = context();
    if (!from_frames_) {
      if (left_files_.empty()) {
        throw ConfigError("no views: connect 'frames' or set 'left' (and 'right')");
      }
      for (std::size_t i = 0; i < left_files_.size(); ++i) {
        add_view(read(left_files_[i]), left_files_[i].filename().string(), left_);
        if (!right_files_.empty()) add_view(read(right_files_[i]), right_files_[i].filename().string(), right_);
      }
    }
    const bool stereo = !right_.empty();
    const std::vector<cv::Point3f> model = chessboard_model_points(pattern_, square_);
    const std::string where = from_frames_ ? "input 'frames'" : left_files_.front().parent_path().string();

    auto mono = [&](const std::vector<View>& views, const char* side) {
      ObjectViews object;
      ImageViews image;
      std::vector<std::string> names;
      for (const auto& v : views) {
        if (!v.found) continue;
        object.push_back(model);
        image.push_back(v.corners);
        names.push_back(v.name);
      }
      try {
        auto r = calibrate_camera(object, image, size_, options_);
        for (std::size_t i = 0; i < names.size(); ++i) {
          ctx.metric("view." + names[i] + ".rms_px", r.per_view_rms_px[i]);
          csv_ << side << ',' << names[i] << ',' << r.per_view_rms_px[i] << '\n';
        }
        return r;
      } catch (const CalibrationInputError& e) {
        throw DataError(where, std::string(side) + " camera: " + e.what() + " of " + std::to_string(views.size()) +
                                   " views with a " + std::to_string(pattern_.width) + "x" +
                                   std::to_string(pattern_.height) + " board");
      }
    };
    csv_ << "camera,view,rms_px\n";
    const CameraCalibrationResult left = mono(left_, "left");
    ctx.metric("rms_left_px", left.rms_px);
    ctx.metric("views_left", static_cast<double>(left.per_view_rms_px.size()));
    Calibration calibration;
    if (stereo) {
      const CameraCalibrationResult right = mono(right_, "right");
      ctx.metric("rms_right_px", right.rms_px);
      ObjectViews object;
      ImageViews l, r;
      std::vector<std::string> names;
      for (std::size_t i = 0; i < left_.size() && i < right_.size(); ++i) {
        if (!left_[i].found || !right_[i].found) continue;
        object.push_back(model);
        l.push_back(left_[i].corners);
        r.push_back(right_[i].corners);
        names.push_back(left_[i].name + "+" + right_[i].name);
      }
      StereoCalibrationResult s;
      try {
        s = calibrate_stereo(object, l, r, left, right, options_);
      } catch (const CalibrationInputError& e) {
        throw DataError(where, std::string("stereo: ") + e.what() + " (pairs with the board in both images)");
      }
      ctx.metric("rms_stereo_px", s.rms_px);
      ctx.metric("views_stereo", static_cast<double>(names.size()));
      ctx.metric("baseline", cv::norm(s.T));
      for (std::size_t i = 0; i < names.size(); ++i)
        csv_ << "stereo," << names[i] << ',' << s.per_view_rms_px[i] << '\n';
      calibration = s.to_calibration();
      write_rectification(s);
      gate("max_rms_right_px", right.rms_px, "right RMS");
      gate("max_rms_stereo_px", s.rms_px, "stereo RMS");
    } else {
      calibration.cameras = {left.model()};
      calibration.errors["rms_left_px"] = left.rms_px;
    }
    gate("max_rms_left_px", left.rms_px, "left RMS");
    if (!reference_.empty()) compare_reference(left);
    write_calibration_file(ctx.artifact_path(calibration_file_), calibration);
    write_file_atomically(ctx.artifact_path("per_view_errors.csv"), csv_.str());
    out.emit("calibration", std::move(calibration));
  }

 private:
  cv::Mat read(const fs::path& file) {
    cv::Mat image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    if (image.empty()) throw DataError(file.string(), "cannot read the image");
    return image;
  }

  void add_view(const cv::Mat& image, const std::string& name, std::vector<View>& views) {
    if (size_.area() == 0) size_ = image.size();
    if (image.size() != size_) {
      throw DataError(name, "image size " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                " differs from the first view's " + std::to_string(size_.width) + "x" +
                                std::to_string(size_.height));
    }
    View v;
    v.name = name;
    v.found = detect_chessboard(image, pattern_, v.corners);
    if (!v.found) {
      context().warn(name + ": no " + std::to_string(pattern_.width) + "x" + std::to_string(pattern_.height) +
                     " chessboard found, view skipped");
    }
    views.push_back(std::move(v));
  }

  void gate(const std::string& name, double value, const std::string& what) {
    const auto it = gates_.find(name);
    if (it == gates_.end() || value <= it->second) return;
    std::ostringstream ss;
    ss << what << " " << value << " above " << name << " = " << it->second;
    context().fail_quality_gate(ss.str());
  }

  void compare_reference(const CameraCalibrationResult& left) {
    cv::FileStorage fs;
    cv::Mat K;
    open_file_storage(fs, reference_);  // a DataError naming the file (and line) for what cannot be read
    try {
      check_matrix_node(fs["camera_matrix"], reference_, "camera_matrix");  // before OpenCV allocates rows x cols
      fs["camera_matrix"] >> K;
    } catch (const cv::Exception& e) {
      throw DataError(reference_, "not an OpenCV YAML/XML file with a 'camera_matrix' (" + e.err + ")");
    }
    if (K.rows != 3 || K.cols != 3) throw DataError(reference_, "no 3x3 'camera_matrix'");
    K.convertTo(K, CV_64F);
    const std::pair<const char*, std::pair<int, int>> entries[] = {
        {"fx", {0, 0}}, {"fy", {1, 1}}, {"cx", {0, 2}}, {"cy", {1, 2}}};
    for (const auto& [name, rc] : entries) {
      const double ref = K.at<double>(rc.first, rc.second);
      const double pct = 100.0 * std::abs(left.K(rc.first, rc.second) - ref) / ref;
      context().metric(std::string("ref_") + name + "_diff_pct", pct);
      gate("max_ref_diff_pct", pct, std::string(name) + " difference to the reference (%)");
    }
  }

  void write_rectification(const StereoCalibrationResult& s) {
    AtomicPath file(context().artifact_path("rectification.yaml"));
    {
      cv::FileStorage fs(file.temp_path().string(), cv::FileStorage::WRITE);
      fs << "R1" << cv::Mat(s.R1) << "R2" << cv::Mat(s.R2) << "P1" << cv::Mat(s.P1) << "P2" << cv::Mat(s.P2) << "Q"
         << cv::Mat(s.Q);
    }
    file.commit();
  }

  cv::Size pattern_;
  double square_ = 1;
  CameraCalibrationOptions options_;
  std::vector<fs::path> left_files_, right_files_;
  std::string reference_;
  std::map<std::string, double> gates_;
  std::string calibration_file_;
  bool from_frames_ = false;
  cv::Size size_;
  std::vector<View> left_, right_;
  std::ostringstream csv_;
};

}  // namespace
}  // namespace mspipe::calibration

MSPIPE_STAGE(mspipe::calibration::ChessboardStage)

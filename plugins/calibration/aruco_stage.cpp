// calibration.aruco: the stage adapter over aruco_board.hpp.
#include <optional>
#include <string>

#include <Eigen/Core>
#include <opencv2/core/eigen.hpp>

#include "aruco_board.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/transform.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe::calibration {
namespace {

CameraIntrinsics from_model(const CameraModel& m) {
  CameraIntrinsics c;
  cv::eigen2cv(m.K(), c.K);
  if (!m.distortion.empty()) c.D = cv::Mat(m.distortion, true).reshape(1, 1);
  c.width = m.width;
  c.height = m.height;
  return c;
}

class ArucoStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("calibration.aruco", "ArUco marker detection and pose; the thesis's board gives reference points")
        .description(
            "OpenCV 4.6's aruco API (detectMarkers, estimatePoseSingleMarkers, estimatePoseBoard). board=marker: "
            "the pose of marker_id (-1: the first found); grid: a GridBoard's pose; thesis: marker_id's pose, and "
            "from it the reference dots at `radius` and the point above the board (section 3.2.2), in the camera "
            "frame, for calibration.board_frame. The camera comes from camera_file, else from the frame. Units: "
            "those of marker_length (and radius). Frames without a pose are skipped with a warning.")
        .input<Frame>("images", "images of the board")
        .output<Transform>("pose", "T_camera_marker (or T_camera_board), per frame with a pose")
        .output<ReferencePoints>("points", "board=thesis: reference dots and the point above, camera frame")
        .param(ParamSpec::text("dictionary", "DICT_6X6_250").help("cv::aruco predefined dictionary"))
        .param(ParamSpec::text("board", "marker").one_of({"marker", "grid", "thesis"}).help("what to estimate"))
        .param(ParamSpec::real("marker_length", 40.0).greater_than(0).help("marker side (the output's unit)"))
        .param(ParamSpec::integer("marker_id", -1).min(-1).help("the marker to use (-1: the first found)"))
        .param(ParamSpec::integers("grid_size", {5, 7}).length(2, 2).min(1).help("grid: markers in x and y"))
        .param(ParamSpec::real("grid_separation", 10.0).greater_than(0).help("grid: gap between markers"))
        .param(ParamSpec::real("radius", 50.0).greater_than(0).help("thesis: radius of the dots' circle"))
        .param(ParamSpec::integer("dots", 8).min(3).help("thesis: number of reference dots"))
        .param(ParamSpec::real("first_angle_deg", 0.0).unit("deg").help("thesis: angle of the first dot from x"))
        .param(ParamSpec::real("above_height", 50.0).greater_than(0).help("thesis: height of the point above"))
        .param(ParamSpec::path("camera_file").optional().help("camera_matrix / distortion_coefficients file"))
        .param(ParamSpec::path("detector_params").optional().help("OpenCV detector parameter file"))
        .param(ParamSpec::flag("refine_corners", false).help("sub-pixel corner refinement"));
  }

  void configure(const Params& p) override {
    options_.dictionary = p.text("dictionary");
    try {
      aruco_dictionary_id(options_.dictionary);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(e.what());
    }
    if (p.has("detector_params")) options_.detector_params = p.path("detector_params");
    options_.refine_corners = p.flag("refine_corners");
    mode_ = p.text("board");
    marker_length_ = p.real("marker_length");
    marker_id_ = static_cast<int>(p.integer("marker_id"));
    grid_.markers_x = static_cast<int>(p.integers("grid_size")[0]);
    grid_.markers_y = static_cast<int>(p.integers("grid_size")[1]);
    grid_.marker_length = marker_length_;
    grid_.marker_separation = p.real("grid_separation");
    board_.radius = p.real("radius");
    board_.dots = static_cast<int>(p.integer("dots"));
    board_.first_angle_deg = p.real("first_angle_deg");
    board_.above_height = p.real("above_height");
    if (p.has("camera_file")) {
      try {
        camera_ = read_camera_intrinsics(p.path("camera_file"));
      } catch (const std::exception& e) {
        throw DataError(p.path("camera_file"), e.what());
      }
    }
  }

  Flow process(const Inputs& in, Outputs& out) override {
    const auto frame = in.get<Frame>("images");
    const double t = in.timestamp("images");
    auto& ctx = context();
    CameraIntrinsics camera;
    if (camera_) {
      camera = *camera_;
    } else if (frame->camera.valid()) {
      camera = from_model(frame->camera);
    } else {
      throw DataError(frame->source, "no camera model: set camera_file or feed frames with a camera");
    }
    const auto markers = detect_markers(frame->image, options_);
    markers_found_ += static_cast<double>(markers.size());
    Transform pose;
    pose.to_frame = "camera";
    if (mode_ == "grid") {
      const auto b = estimate_grid_board_pose(markers, grid_, camera, options_);
      if (!b) return skip(frame->source, markers.size());
      pose.T_to_from = b->T_camera_board;
      pose.rmse = b->reprojection_px;
      pose.from_frame = "board";
    } else {
      std::vector<MarkerDetection> chosen;
      for (const auto& m : markers)
        if (marker_id_ < 0 || m.id == marker_id_) {
          chosen.push_back(m);
          break;
        }
      if (chosen.empty()) return skip(frame->source, markers.size());
      const MarkerPose mp = estimate_marker_poses(chosen, marker_length_, camera).front();
      pose.T_to_from = mp.T_camera_marker;
      pose.rmse = mp.reprojection_px;
      pose.from_frame = "marker" + std::to_string(mp.id);
    }
    ++poses_;
    ctx.metric("markers_found", markers_found_);
    ctx.metric("poses", static_cast<double>(poses_));
    ctx.metric("reprojection_px", pose.rmse);
    if (mode_ == "thesis") {
      ReferencePoints points = thesis_board_points(pose.T_to_from, board_);
      points.timestamp = t;
      out.emit("points", std::move(points), t);
    }
    out.emit("pose", std::move(pose), t);
    return Flow::kContinue;
  }

 private:
  Flow skip(const std::string& source, std::size_t found) {
    context().warn(source + ": no pose (" + std::to_string(found) + " marker(s) found)");
    return Flow::kContinue;
  }

  ArucoOptions options_;
  std::string mode_;
  double marker_length_ = 40;
  int marker_id_ = -1;
  GridBoardSpec grid_;
  ThesisBoard board_;
  std::optional<CameraIntrinsics> camera_;
  double markers_found_ = 0;
  std::uint64_t poses_ = 0;
};

}  // namespace
}  // namespace mspipe::calibration

MSPIPE_STAGE(mspipe::calibration::ArucoStage)

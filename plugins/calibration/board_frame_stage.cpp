// calibration.board_frame: the stage adapter over board_frame() and point_handeye() (point_handeye.hpp).
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "mspipe/artifact.hpp"
#include "mspipe/payloads/calibration.hpp"
#include "mspipe/payloads/transform.hpp"
#include "mspipe/plugin.hpp"
#include "point_handeye.hpp"

namespace mspipe::calibration {
namespace {

std::vector<Eigen::Vector3d> to_points(const std::vector<double>& n, const std::string& name) {
  if (n.size() % 3 != 0) throw ConfigError(name + ": " + std::to_string(n.size()) + " numbers; give x y z per point");
  std::vector<Eigen::Vector3d> p;
  for (std::size_t i = 0; i + 2 < n.size(); i += 3) p.emplace_back(n[i], n[i + 1], n[i + 2]);
  return p;
}

class BoardFrameStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("calibration.board_frame",
                     "World frame from touched and seen reference points (thesis eq. 3.5-3.7) and the hand-eye")
        .description(
            "The arm's touched points (parameter `touched`, x y z per point in the arm's base frame, ordered as on "
            "the board; `touched_above`: the point above the board) and the same points seen by the camera (input "
            "`seen`, e.g. calibration.aruco with board=thesis) give a board frame each; their composition is "
            "T_base_camera (method=plane, the thesis) or the least-squares fit on the correspondences "
            "(method=umeyama). With base_to_hand (T_base_hand, 16 numbers row-major, e.g. the ECM's pose when "
            "the camera saw the board) the camera-to-hand transform too. Metrics: plane_rms, residual_rms, "
            "residual_max (the points' unit). Writes calibration_file with base_world, camera_world, base_camera "
            "(and hand_camera).")
        .input<ReferencePoints>("seen", "the reference points in the camera frame")
        .output<Transform>("camera_to_base", "T_base_camera")
        .output<Transform>("world_in_base", "T_base_world, the board frame in the arm's base")
        .output<Calibration>("calibration", "every transform, named to_from")
        .param(ParamSpec::reals("touched", {}).help("touched points, x y z each, in the base frame (>= 3 points)"))
        .param(ParamSpec::reals("touched_above", {})
                   .length(0, 3)
                   .help("the arm's point above the board ([]: "
                         "the ordering fixes the normal's sign)"))
        .param(ParamSpec::reals("base_to_hand", {}).length(0, 16).help("T_base_hand, 16 numbers row-major"))
        .param(ParamSpec::text("method", "plane").one_of({"plane", "umeyama"}).help("plane: thesis; umeyama: LSQ"))
        .param(ParamSpec::text("base_frame", "base").help("name of the arm's base frame"))
        .param(ParamSpec::artifact("calibration_file", "board_frame.yaml").help("artifact: the transforms"));
  }

  void configure(const Params& p) override {
    touched_.on_board = to_points(p.reals("touched"), "touched");
    if (touched_.on_board.size() < 3)
      throw ConfigError("touched: " + std::to_string(touched_.on_board.size()) + " point(s); at least 3 are needed");
    const auto& above = p.reals("touched_above");
    if (above.size() == 3)
      touched_.above = Eigen::Vector3d(above[0], above[1], above[2]);
    else if (!above.empty())
      throw ConfigError("touched_above: give x y z, or [] for none");
    const auto& hand = p.reals("base_to_hand");
    if (hand.size() == 16) {
      Eigen::Isometry3d T;
      for (int i = 0; i < 16; ++i) T.matrix()(i / 4, i % 4) = hand[static_cast<std::size_t>(i)];
      T_base_hand_ = T;
    } else if (!hand.empty()) {
      throw ConfigError("base_to_hand: 16 numbers (4x4 row-major), or [] for none");
    }
    umeyama_ = p.text("method") == "umeyama";
    base_frame_ = p.text("base_frame");
    file_ = p.text("calibration_file");
    try {
      board_frame(touched_);
    } catch (const FrameError& e) {
      throw ConfigError(std::string("touched: ") + e.what());
    }
  }

  Flow process(const Inputs& in, Outputs& out) override {
    const auto seen = in.get<ReferencePoints>("seen");
    const double t = in.timestamp("seen");
    PointHandEye r;
    try {
      r = umeyama_ ? point_handeye_umeyama(touched_, *seen, T_base_hand_)
                   : point_handeye(touched_, *seen, T_base_hand_);
    } catch (const FrameError& e) {
      throw DataError("input 'seen'", e.what());
    }
    auto& ctx = context();
    ctx.metric("plane_rms", board_frame(touched_).plane_rms);
    ctx.metric("residual_rms", r.rms);
    ctx.metric("residual_max", r.max);
    Transform T;
    T.T_to_from = r.T_base_camera;
    T.from_frame = seen->frame.empty() ? "camera" : seen->frame;
    T.to_frame = base_frame_;
    T.rmse = r.rms;
    out.emit("camera_to_base", T, t);
    Transform W;
    W.T_to_from = r.T_base_world;
    W.from_frame = "world";
    W.to_frame = base_frame_;
    out.emit("world_in_base", W, t);
    Calibration c;
    c.transforms["base_world"] = r.T_base_world;
    c.transforms["camera_world"] = r.T_camera_world;
    c.transforms["base_camera"] = r.T_base_camera;
    if (r.T_hand_camera) c.transforms["hand_camera"] = *r.T_hand_camera;
    c.errors["residual_rms"] = r.rms;
    c.errors["residual_max"] = r.max;
    last_ = c;
    out.emit("calibration", std::move(c), t);
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    if (!last_) return;
    // OpenCV YAML, the calibration files' format (no camera here: only the transforms and errors).
    AtomicPath path(context().artifact_path(file_));
    {
      cv::FileStorage fs(path.temp_path().string(), cv::FileStorage::WRITE);
      for (const auto& [name, T] : last_->transforms) {
        cv::Mat m;
        cv::eigen2cv(Eigen::Matrix4d(T.matrix()), m);
        fs << name << m;
      }
      for (const auto& [name, value] : last_->errors) fs << name << value;
    }
    path.commit();
  }

 private:
  ReferencePoints touched_;
  std::optional<Eigen::Isometry3d> T_base_hand_;
  bool umeyama_ = false;
  std::string base_frame_, file_;
  std::optional<Calibration> last_;
};

}  // namespace
}  // namespace mspipe::calibration

MSPIPE_STAGE(mspipe::calibration::BoardFrameStage)

// calibration.handeye: AX=XB with every OpenCV method, and the thesis's
// point-based method with its Umeyama refinement (point_handeye.hpp).
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "calibration_files.hpp"
#include "handeye_methods.hpp"
#include "mspipe/artifact.hpp"
#include "mspipe/io/calibration_yaml.hpp"
#include "mspipe/payloads/calibration.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/plugin.hpp"
#include "point_handeye.hpp"

namespace mspipe::calibration {
namespace {

namespace fs = std::filesystem;

Eigen::Isometry3d read_pose(const fs::path& file) {
  const Eigen::MatrixXd m = read_text_matrix(file, 4, 4);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = m;
  const Eigen::Matrix3d R = T.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-3) {
    throw DataError(file.string(), "the 3x3 block is not a rotation");
  }
  return T;
}

// SciKit-Surgery's calib.l2r.txt: the 3x3 rotation, then the translation as a fourth row.
Eigen::Isometry3d read_l2r(const fs::path& file) {
  const Eigen::MatrixXd m = read_text_matrix(file, 4, 3);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = m.topRows(3);
  T.translation() = m.row(3).transpose();
  const Eigen::Matrix3d R = T.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-3) {
    throw DataError(file.string(), "the 3x3 block is not a rotation");
  }
  return T;
}

std::map<long, fs::path> by_number(const std::vector<fs::path>& files) {
  std::map<long, fs::path> m;
  for (const auto& f : files) {
    const auto n = view_number(f);
    if (!n) throw DataError(f.string(), "no view number in the file name");
    m[*n] = f;
  }
  return m;
}

std::string format(double v) {
  std::ostringstream ss;
  ss << v;
  return ss.str();
}

class HandEyeStage : public Stage {
 public:
  static StageSpec spec() {
    std::vector<std::string> methods;
    for (auto m : all_handeye_methods()) methods.emplace_back(to_string(m));
    methods.emplace_back("point");
    methods.emplace_back("point_umeyama");
    return StageSpec("calibration.handeye",
                     "Hand-eye calibration: AX=XB (OpenCV's 7 methods) and the point-based method")
        .description(
            "AX=XB methods (tsai, park, horaud, andreff, daniilidis: cv::calibrateHandEye; shah, li: "
            "cv::calibrateRobotWorldHandEye) from paired hand poses T_base_hand (from hand_files, 4x4 text, made "
            "relative to base_files when given: T_base_hand = T_tracker_base^-1 T_tracker_hand) and the camera's "
            "poses in the target frame ('target_poses', e.g. calibration.dotgrid's board_poses; paired by view "
            "number = timestamp). The point-based method of the thesis ('point') and its least-squares refinement "
            "('point_umeyama') take streams of reference points touched by the arm ('touched', base frame) and "
            "seen by the camera ('seen'), with the hand's pose ('hand_pose', T_world_camera read as T_base_hand). "
            "Metrics per method <node>.<method>.residual_mm / .residual_deg (mean per pose; for the point methods "
            "the RMS per point), and for the primary method .residual_mm, .residual_deg, .ref_rotation_deg, "
            ".ref_translation_mm (against 'reference', first brought into X's convention T_hand_camera by "
            "reference_convention: camera_hand for SciKit-Surgery's handeye files, which map marker to camera). "
            "With reference_right and the input calibration's stereo extrinsics (cam0_cam1): ref_right_* (the "
            "right camera's X = X T_cam0_cam1 against it) and ref_rig_* (the rig the two references imply, "
            "T_cam0_cam1 = ref_left^-1 ref_right, against ours); with reference_l2r (SciKit-Surgery's calib.l2r.txt: "
            "3x3 then a translation row, T_right_left) ref_l2r_*. ref_as_given / ref_as_inverse .residual_mm/_deg: the "
            "spread the reference file leaves as T_hand_camera / as its inverse (ref_fit: the declared reading). "
            "Writes calibration_file: the input calibration plus "
            "transform_name (the primary method's X = T_hand_camera), and handeye_residuals.csv.")
        .input<Trajectory>("target_poses", "camera in the target frame per view (timestamp: view number)",
                           kPortLatched | kPortOptional)
        .input<Calibration>("calibration", "cameras to write with the hand-eye", kPortLatched | kPortOptional)
        .input<ReferencePoints>("touched", "point methods: reference points touched by the arm", kPortOptional)
        .input<ReferencePoints>("seen", "point methods: the same points seen by the camera", kPortOptional)
        .input<CameraPose>("hand_pose", "point methods: T_base_hand when the points were seen", kPortOptional)
        .output<Calibration>("result", "the input calibration plus the hand-eye (at end of stream)")
        .param(ParamSpec::path("hand_files").optional().help("glob of 4x4 hand poses (tracker->hand), numbered"))
        .param(ParamSpec::path("base_files").optional().help("glob of 4x4 base poses (tracker->base), numbered"))
        .param(ParamSpec::texts("methods", {"tsai", "park", "horaud", "andreff", "daniilidis", "shah", "li"})
                   .one_of(methods)
                   .length(1, 9)
                   .help("methods to run"))
        .param(ParamSpec::text("primary", "tsai").one_of(methods).help("method whose X is written and compared"))
        .param(ParamSpec::path("reference").optional().help("reference hand-eye (4x4 text)"))
        .param(ParamSpec::text("reference_convention", "hand_camera")
                   .one_of({"hand_camera", "camera_hand"})
                   .help("hand_camera: the reference maps camera to hand coordinates (T_hand_camera, like X); "
                         "camera_hand: it maps hand to camera (T_camera_hand, SciKit-Surgery's 'handeye')"))
        .param(ParamSpec::path("reference_right")
                   .optional()
                   .help("reference hand-eye of the right camera (4x4 text, same convention as 'reference')"))
        .param(ParamSpec::path("reference_l2r")
                   .optional()
                   .help("reference stereo extrinsics, SciKit-Surgery layout: 3x3 rotation then a translation row, "
                         "mapping left-camera to right-camera coordinates"))
        .param(ParamSpec::integer("min_poses", 3).min(3))
        .param(ParamSpec::real("min_rotation_deg", 1.0).range(0, 89).unit("deg"))
        .param(ParamSpec::real("min_axis_spread_deg", 5.0).range(0, 89).unit("deg"))
        .param(ParamSpec::real("max_residual_mm").optional().min(0).unit("mm").help("quality gate (primary)"))
        .param(ParamSpec::text("transform_name", "handeye_left").help("key of X in the calibration file"))
        .param(ParamSpec::artifact("calibration_file", "calibration.yaml").help("artifact"));
  }

  void configure(const Params& p) override {
    const std::string& node = context().node_name();
    for (const auto& m : p.texts("methods")) methods_.push_back(m);
    primary_ = p.text("primary");
    if (std::find(methods_.begin(), methods_.end(), primary_) == methods_.end()) methods_.push_back(primary_);
    options_.min_poses = static_cast<int>(p.integer("min_poses"));
    options_.min_rotation_deg = p.real("min_rotation_deg");
    options_.min_axis_spread_deg = p.real("min_axis_spread_deg");
    if (const auto problem = options_.validate(); !problem.empty()) throw ConfigError(node + ": " + problem);
    if (p.has("hand_files")) hand_files_ = by_number(list_files(p.path("hand_files")));
    if (p.has("base_files")) {
      if (!p.has("hand_files")) throw ConfigError(node + ": base_files is set but hand_files is not");
      base_files_ = by_number(list_files(p.path("base_files")));
    }
    const bool camera_hand = p.text("reference_convention") == "camera_hand";
    if (p.has("reference")) {
      reference_ = read_pose(p.path("reference"));
      if (camera_hand) reference_ = reference_->inverse();
      reference_is_inverted_ = camera_hand;
    }
    if (p.has("reference_right")) {
      if (!reference_) throw ConfigError(node + ": reference_right is set but reference is not");
      reference_right_ = read_pose(p.path("reference_right"));
      if (camera_hand) reference_right_ = reference_right_->inverse();
    }
    if (p.has("reference_l2r")) reference_l2r_ = read_l2r(p.path("reference_l2r"));
    if (p.has("max_residual_mm")) max_residual_mm_ = p.real("max_residual_mm");
    transform_name_ = p.text("transform_name");
    calibration_file_ = p.text("calibration_file");
  }

  Flow process(const Inputs& in, Outputs&) override {
    if (auto t = in.get<Trajectory>("target_poses")) target_poses_ = t;
    if (auto c = in.get<Calibration>("calibration")) calibration_ = c;
    const auto touched = in.get<ReferencePoints>("touched");
    const auto seen = in.get<ReferencePoints>("seen");
    if (touched && seen) {
      const auto hand = in.get<CameraPose>("hand_pose");
      point_sets_.push_back(
          {*touched, *seen,
           hand ? std::optional<Eigen::Isometry3d>(hand->T_world_camera) : std::optional<Eigen::Isometry3d>()});
    }
    return Flow::kContinue;
  }

  void finish(Outputs& out) override {
    auto& ctx = context();
    std::vector<Eigen::Isometry3d> hands, cameras;
    std::vector<long> views;
    const bool axxb = std::any_of(methods_.begin(), methods_.end(),
                                  [](const std::string& m) { return parse_handeye_method(m).has_value(); });
    if (axxb) load_pose_pairs(hands, cameras, views);
    std::ostringstream csv;
    csv << "method,item,residual_mm,residual_deg\n";
    std::optional<Eigen::Isometry3d> primary_X;
    for (const auto& name : methods_) {
      Eigen::Isometry3d X;
      double residual_mm = 0, residual_deg = std::nan("");
      if (const auto method = parse_handeye_method(name)) {
        HandEyeResult r;
        try {
          r = solve_handeye(hands, cameras, *method, options_);
        } catch (const HandEyeInputError& e) {
          throw DataError(pose_source_, e.what());
        }
        for (std::size_t i = 0; i < views.size(); ++i) {
          csv << name << ',' << views[i] << ',' << r.residual_translation[i] << ',' << r.residual_rotation_deg[i]
              << '\n';
        }
        X = r.T_hand_camera;
        residual_mm = r.mean_translation;
        residual_deg = r.mean_rotation_deg;
      } else {
        X = solve_point_method(name, csv, residual_mm);
      }
      ctx.metric(name + ".residual_mm", residual_mm);
      if (!std::isnan(residual_deg)) ctx.metric(name + ".residual_deg", residual_deg);
      if (reference_) {
        ctx.metric(name + ".ref_rotation_deg", rotation_difference_deg(*reference_, X));
        ctx.metric(name + ".ref_translation_mm", (reference_->translation() - X.translation()).norm());
      }
      if (name == primary_) {
        primary_X = X;
        ctx.metric("residual_mm", residual_mm);
        if (!std::isnan(residual_deg)) ctx.metric("residual_deg", residual_deg);
        if (max_residual_mm_ >= 0 && residual_mm > max_residual_mm_) {
          ctx.fail_quality_gate(name + " residual " + format(residual_mm) +
                                " mm above max_residual_mm = " + format(max_residual_mm_));
        }
      }
    }
    if (reference_ && axxb) {
      // Which convention the reference fits the data in: the spread of T_base_hand X T_camera_target over the
      // poses (a right X makes the target stand still). ref_as_given takes the file's matrix as T_hand_camera,
      // ref_as_inverse its inverse, whatever reference_convention says; ref_fit is the declared reading.
      const Eigen::Isometry3d file = reference_is_inverted_ ? reference_->inverse() : *reference_;
      for (const bool inverse : {false, true}) {
        HandEyeResult r;
        r.T_hand_camera = inverse ? file.inverse() : file;
        handeye_residuals(hands, cameras, r, true);
        ctx.metric(std::string("ref_as_") + (inverse ? "inverse" : "given") + ".residual_mm", r.mean_translation);
        ctx.metric(std::string("ref_as_") + (inverse ? "inverse" : "given") + ".residual_deg", r.mean_rotation_deg);
        if (inverse == reference_is_inverted_) {
          ctx.metric("ref_fit.residual_mm", r.mean_translation);
          ctx.metric("ref_fit.residual_deg", r.mean_rotation_deg);
        }
      }
    }
    if (reference_ && primary_X) {
      ctx.metric("ref_rotation_deg", rotation_difference_deg(*reference_, *primary_X));
      ctx.metric("ref_translation_mm", (reference_->translation() - primary_X->translation()).norm());
      compare_stereo(*primary_X);
    }
    Calibration calibration = calibration_ ? *calibration_ : Calibration{};
    calibration.transforms[transform_name_] = *primary_X;
    write_calibration_file(ctx.artifact_path(calibration_file_), calibration);
    write_file_atomically(ctx.artifact_path("handeye_residuals.csv"), csv.str());
    out.emit("result", std::move(calibration));
  }

 private:
  struct PointSet {
    ReferencePoints touched, seen;
    std::optional<Eigen::Isometry3d> T_base_hand;
  };

  // The right camera and the rig against reference_right / reference_l2r, with our stereo extrinsics.
  void compare_stereo(const Eigen::Isometry3d& X) {
    auto& ctx = context();
    if (!reference_right_ && !reference_l2r_) return;
    const auto rig = calibration_ ? calibration_->transforms.find("cam0_cam1")
                                  : std::map<std::string, Eigen::Isometry3d>::const_iterator();
    if (!calibration_ || rig == calibration_->transforms.end()) {
      ctx.warn("reference_right / reference_l2r need the input calibration's stereo extrinsics: not compared");
      return;
    }
    const Eigen::Isometry3d& T_left_right = rig->second;  // right-camera coordinates -> left camera
    if (reference_right_) {
      const Eigen::Isometry3d X_right = X * T_left_right;
      ctx.metric("ref_right_rotation_deg", rotation_difference_deg(*reference_right_, X_right));
      ctx.metric("ref_right_translation_mm", (reference_right_->translation() - X_right.translation()).norm());
      const Eigen::Isometry3d ref_rig = reference_->inverse() * *reference_right_;
      ctx.metric("ref_rig_baseline_mm", ref_rig.translation().norm());
      ctx.metric("ref_rig_rotation_deg", rotation_difference_deg(ref_rig, T_left_right));
      ctx.metric("ref_rig_translation_mm", (ref_rig.translation() - T_left_right.translation()).norm());
    }
    if (reference_l2r_) {
      const Eigen::Isometry3d ref_left_right = reference_l2r_->inverse();
      ctx.metric("ref_l2r_baseline_mm", ref_left_right.translation().norm());
      ctx.metric("ref_l2r_rotation_deg", rotation_difference_deg(ref_left_right, T_left_right));
      ctx.metric("ref_l2r_translation_mm", (ref_left_right.translation() - T_left_right.translation()).norm());
      if (reference_right_) {
        // SciKit-Surgery writes right handeye = l2r * left handeye (both T_camera_hand).
        const Eigen::Isometry3d implied = *reference_ * ref_left_right;
        ctx.metric("ref_l2r_vs_ref_right_rotation_deg", rotation_difference_deg(*reference_right_, implied));
        ctx.metric("ref_l2r_vs_ref_right_translation_mm",
                   (reference_right_->translation() - implied.translation()).norm());
      }
    }
  }

  void load_pose_pairs(std::vector<Eigen::Isometry3d>& hands, std::vector<Eigen::Isometry3d>& cameras,
                       std::vector<long>& views) {
    const std::string& node = context().node_name();
    if (hand_files_.empty()) throw ConfigError(node + ": the AX=XB methods need hand_files");
    if (!target_poses_) throw ConfigError(node + ": the AX=XB methods need the 'target_poses' input");
    pose_source_ = hand_files_.begin()->second.parent_path().string();
    for (const auto& pose : target_poses_->poses) {
      const long n = std::lround(pose.timestamp);
      const auto hand = hand_files_.find(n);
      if (hand == hand_files_.end()) {
        context().warn("view " + std::to_string(n) + ": no hand pose file, view skipped");
        continue;
      }
      Eigen::Isometry3d T = read_pose(hand->second);
      if (!base_files_.empty()) {
        const auto base = base_files_.find(n);
        if (base == base_files_.end()) {
          context().warn("view " + std::to_string(n) + ": no base pose file, view skipped");
          continue;
        }
        T = read_pose(base->second).inverse() * T;
      }
      hands.push_back(T);
      cameras.push_back(pose.T_world_camera.inverse());
      views.push_back(n);
    }
    context().metric("poses", static_cast<double>(hands.size()));
  }

  Eigen::Isometry3d solve_point_method(const std::string& name, std::ostringstream& csv, double& rms) {
    const std::string& node = context().node_name();
    if (point_sets_.empty()) {
      throw ConfigError(node + ": method '" + name + "' needs the 'touched' and 'seen' inputs");
    }
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < point_sets_.size(); ++i) {
      const auto& s = point_sets_[i];
      PointHandEye r;
      try {
        r = name == "point" ? point_handeye(s.touched, s.seen, s.T_base_hand)
                            : point_handeye_umeyama(s.touched, s.seen, s.T_base_hand);
      } catch (const FrameError& e) {
        throw DataError("input 'touched'/'seen' item " + std::to_string(i), e.what());
      }
      X = r.T_hand_camera ? *r.T_hand_camera : r.T_base_camera;
      for (double e : r.residuals) {
        sum += e * e;
        ++count;
      }
      csv << name << ',' << i << ',' << r.rms << ",\n";
    }
    rms = count > 0 ? std::sqrt(sum / static_cast<double>(count)) : 0;
    return X;  // the last item's (one calibration per run is the thesis's procedure)
  }

  std::vector<std::string> methods_;
  std::string primary_;
  HandEyeOptions options_;
  std::map<long, fs::path> hand_files_, base_files_;
  std::optional<Eigen::Isometry3d> reference_, reference_right_, reference_l2r_;  ///< reference(s) as T_hand_camera
  bool reference_is_inverted_ = false;                                            ///< camera_hand: file inverted
  double max_residual_mm_ = -1;
  std::string transform_name_, calibration_file_;
  std::shared_ptr<const Trajectory> target_poses_;
  std::shared_ptr<const Calibration> calibration_;
  std::vector<PointSet> point_sets_;
  std::string pose_source_;
};

}  // namespace
}  // namespace mspipe::calibration

MSPIPE_STAGE(mspipe::calibration::HandEyeStage)

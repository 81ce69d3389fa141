#include "dvrk_simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "aruco_board.hpp"
#include "board_frame.hpp"
#include "point_handeye.hpp"

namespace mspipe::calibration {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Isometry3d pose(double rx, double ry, double rz, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = t;
  return T;
}

// A camera at `eye` looking at `target`, its y axis roughly along -`up`.
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(up).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

double rotation_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() / kDeg;
}

class Simulator {
 public:
  explicit Simulator(const DvrkSimulationOptions& o) : o_(o), rng_(o.seed) {
    K_ = (cv::Mat_<double>(3, 3) << 640, 0, 640, 0, 640, 360, 0, 0, 1);  // 1280x720, ~90 deg horizontal FOV
    // The truth. World = the board frame (z up, origin at the marker's centre).
    T_world_cam_ = look_at({0, -0.35 * o.camera_distance_mm, o.camera_distance_mm}, {0, 0, 0}, {0, 1, 0});
    T_ecmtip_cam_ = pose(3 * kDeg, -4 * kDeg, 8 * kDeg, {5, 30, 40});
    T_world_ecmbase_ = pose(0.1, 0.2, 1.0, {50, -300, 450});
    T_ecmbase_ecmtip_ = T_world_ecmbase_.inverse() * T_world_cam_ * T_ecmtip_cam_.inverse();
    T_world_psm_[0] = pose(0.05, -0.1, 0.8, {-250, 100, 150});
    T_world_psm_[1] = pose(-0.08, 0.12, -2.3, {250, 120, 160});
  }

  DvrkSimulationResult run() {
    // The camera's view of the board (shared by every method: the marker pose, aligned on the depth).
    const Eigen::Isometry3d T_cam_world_est =
        observe(T_world_cam_.inverse(), o_.board_marker_mm, o_.board_depth_samples, o_.marker_views);
    ThesisBoard board;
    board.radius = o_.board_radius_mm;
    board.dots = o_.board_dots;
    board.above_height = o_.above_mm;
    const ReferencePoints seen = thesis_board_points(T_cam_world_est, board);
    const ReferencePoints model = thesis_board_model(board);

    // Point-based: each arm touches the dots and is lifted above the board.
    auto touch = [&](const Eigen::Isometry3d& T_base_world) {
      ReferencePoints p;
      for (const auto& d : model.on_board) p.on_board.push_back(T_base_world * d + noise3(o_.robot_noise_mm));
      p.above = T_base_world * Eigen::Vector3d(uniform(-15, 15), uniform(-15, 15), o_.above_mm + uniform(-10, 10));
      return p;
    };
    const ReferencePoints ecm_touch = touch(T_world_ecmbase_.inverse());
    const ReferencePoints psm_touch[2] = {touch(T_world_psm_[0].inverse()), touch(T_world_psm_[1].inverse())};
    const Eigen::Isometry3d ecm_reported = noisy_pose(T_ecmbase_ecmtip_);

    struct Calib {
      Eigen::Isometry3d T_psm_cam[2], T_psm_world[2];
      Eigen::Isometry3d T_ecmtip_cam;
    };
    std::map<std::string, Calib> calib;
    for (int variant = 0; variant < 2; ++variant) {
      Calib c;
      const auto solve = [&](const ReferencePoints& touched, const std::optional<Eigen::Isometry3d>& hand) {
        return variant == 0 ? point_handeye(touched, seen, hand) : point_handeye_umeyama(touched, seen, hand);
      };
      c.T_ecmtip_cam = *solve(ecm_touch, ecm_reported).T_hand_camera;
      for (int k = 0; k < 2; ++k) {
        const PointHandEye r = solve(psm_touch[k], std::nullopt);
        c.T_psm_cam[k] = r.T_base_camera;
        // The thesis: the arm's own board frame; the refinement: the world through the camera.
        c.T_psm_world[k] = variant == 0 ? r.T_base_world : r.T_base_camera * T_cam_world_est;
      }
      calib[variant == 0 ? "point" : "point_umeyama"] = c;
    }
    {  // Tsai: only the hand-eye X = T_ecmtip_cam; the arms' frames from the same touching.
      Calib c;
      c.T_ecmtip_cam = tsai_eye_in_hand();
      const Eigen::Isometry3d T_ecmbase_world = board_frame(ecm_touch).T_points_board;
      const Eigen::Isometry3d T_world_cam_tree = T_ecmbase_world.inverse() * ecm_reported * c.T_ecmtip_cam;
      for (int k = 0; k < 2; ++k) {
        c.T_psm_world[k] = board_frame(psm_touch[k]).T_points_board;
        c.T_psm_cam[k] = c.T_psm_world[k] * T_world_cam_tree;
      }
      calib["tsai"] = c;
    }

    DvrkSimulationResult result;
    for (const auto& name : dvrk_methods()) {
      const Calib& c = calib.at(name);
      DvrkMethodResult m;
      m.ecm_handeye_rotation_deg = rotation_deg(c.T_ecmtip_cam, T_ecmtip_cam_);
      m.ecm_handeye_translation_mm = (c.T_ecmtip_cam.translation() - T_ecmtip_cam_.translation()).norm();
      const Eigen::Isometry3d T_psm1_cam_true = T_world_psm_[0].inverse() * T_world_cam_;
      m.psm1_base_rotation_deg = rotation_deg(c.T_psm_cam[0], T_psm1_cam_true);
      m.psm1_base_translation_mm = (c.T_psm_cam[0].translation() - T_psm1_cam_true.translation()).norm();
      m.grasping = grasping(c.T_psm_cam);
      for (int r = 10; r <= 40; r += 10) m.dual_arm[r] = dual_arm(c.T_psm_world, r);
      m.spiral = spiral(c.T_psm_cam[0], c.T_psm_world[0]);
      result.methods[name] = m;
    }
    return result;
  }

 private:
  double gauss(double sigma) { return sigma > 0 ? std::normal_distribution<double>(0.0, sigma)(rng_) : 0.0; }
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  Eigen::Vector3d noise3(double rms) {
    const double s = rms / std::sqrt(3.0);
    return {gauss(s), gauss(s), gauss(s)};
  }
  Eigen::Matrix3d small_rotation(double sigma_deg) {
    return (Eigen::AngleAxisd(gauss(sigma_deg * kDeg), Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(gauss(sigma_deg * kDeg), Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(gauss(sigma_deg * kDeg), Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
  }
  // A kinematic reading of a pose.
  Eigen::Isometry3d noisy_pose(const Eigen::Isometry3d& T) {
    Eigen::Isometry3d r = T;
    r.linear() = T.linear() * small_rotation(o_.robot_rotation_noise_deg);
    r.translation() += noise3(o_.robot_noise_mm);
    return r;
  }

  // A measured point: its pixel (with noise) and its depth (2% per sample, averaged).
  Eigen::Vector3d measure_point(const Eigen::Vector3d& p_cam, int depth_samples) {
    const double fx = K_.at<double>(0, 0), cx = K_.at<double>(0, 2), cy = K_.at<double>(1, 2);
    const double u = fx * p_cam.x() / p_cam.z() + cx + gauss(o_.pixel_noise_px);
    const double v = fx * p_cam.y() / p_cam.z() + cy + gauss(o_.pixel_noise_px);
    const double z = p_cam.z() * (1.0 + gauss(o_.depth_noise / std::sqrt(std::max(1, depth_samples))));
    return {(u - cx) / fx * z, (v - cy) / fx * z, z};
  }

  // The pose of a square marker of side `side`: PnP on its corners with pixel
  // noise, over `views` frames (rotations by their chordal mean, positions
  // averaged: the thesis's "stable pose of the ArUco marker"), then its depth
  // aligned on the depth map at its centre (`depth_samples` samples). Only the
  // distance is aligned: the orientation is the PnP one.
  Eigen::Isometry3d observe(const Eigen::Isometry3d& T_cam_marker, double side, int depth_samples, int views) {
    const double h = side / 2;
    const std::vector<cv::Point3d> object = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
    const double fx = K_.at<double>(0, 0), cx = K_.at<double>(0, 2), cy = K_.at<double>(1, 2);
    Eigen::Matrix3d r_sum = Eigen::Matrix3d::Zero();
    Eigen::Vector3d t_sum = Eigen::Vector3d::Zero();
    for (int view = 0; view < views; ++view) {
      std::vector<cv::Point2d> image;
      for (const auto& q : object) {
        const Eigen::Vector3d p = T_cam_marker * Eigen::Vector3d(q.x, q.y, q.z);
        image.emplace_back(fx * p.x() / p.z() + cx + gauss(o_.pixel_noise_px),
                           fx * p.y() / p.z() + cy + gauss(o_.pixel_noise_px));
      }
      cv::Mat rvec, tvec;
      cv::solvePnP(object, image, K_, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE_SQUARE);
      cv::Mat R;
      cv::Rodrigues(rvec, R);
      Eigen::Matrix3d r;
      Eigen::Vector3d t;
      cv::cv2eigen(R, r);
      cv::cv2eigen(tvec, t);
      r_sum += r;
      t_sum += t;
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r_sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
    if (r.determinant() < 0) r = svd.matrixU() * Eigen::Vector3d(1, 1, -1).asDiagonal() * svd.matrixV().transpose();
    const Eigen::Vector3d t = t_sum / views;
    const double z_true = T_cam_marker.translation().z();
    const double z_depth = z_true * (1.0 + gauss(o_.depth_noise / std::sqrt(std::max(1, depth_samples))));
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = r;
    T.translation() = t * (z_depth / t.z());
    return T;
  }

  static void split(const Eigen::Isometry3d& T, std::vector<cv::Mat>& Rs, std::vector<cv::Mat>& ts) {
    cv::Mat R, t;
    cv::eigen2cv(Eigen::Matrix3d(T.linear()), R);
    cv::eigen2cv(Eigen::Vector3d(T.translation()), t);
    Rs.push_back(R);
    ts.push_back(t);
  }
  static Eigen::Isometry3d join(const cv::Mat& R, const cv::Mat& t) {
    Eigen::Matrix3d r;
    Eigen::Vector3d v;
    cv::cv2eigen(R, r);
    cv::cv2eigen(t, v);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = r;
    T.translation() = v;
    return T;
  }

  // True when the whole marker of side `side` projects inside the 1280x720 image, in front of the camera.
  bool in_view(const Eigen::Isometry3d& T_cam_marker, double side) const {
    const double h = side / 2, fx = K_.at<double>(0, 0), cx = K_.at<double>(0, 2), cy = K_.at<double>(1, 2);
    for (const auto& q :
         {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(-h, -h, 0)}) {
      const Eigen::Vector3d p = T_cam_marker * q;
      if (p.z() <= 0) return false;
      const double u = fx * p.x() / p.z() + cx, v = fx * p.y() / p.z() + cy;
      if (u < 0 || u > 2 * cx || v < 0 || v > 2 * cy) return false;
    }
    return T_cam_marker.linear().col(2).z() < 0;  // the marker faces the camera
  }

  // ECM (camera in hand), the hand-eye step only: X = T_ecmtip_cam. The ECM
  // pivots about its remote centre of motion, `ecm_rcm_mm` behind the tip
  // along the shaft (the tip's z): pitch and yaw about the RCM, roll about the
  // shaft, insertion along it; poses that lose the board marker are redrawn.
  Eigen::Isometry3d tsai_eye_in_hand() {
    std::vector<cv::Mat> Rg, tg, Rc, tc;
    const Eigen::Isometry3d T_base_tip0 = T_ecmbase_ecmtip_;
    Eigen::Isometry3d to_rcm = Eigen::Isometry3d::Identity();
    to_rcm.translation() = Eigen::Vector3d(0, 0, -o_.ecm_rcm_mm);
    for (int i = 0; i < o_.tsai_poses; ++i) {
      Eigen::Isometry3d T_base_tip, T_cam_world;
      for (int attempt = 0;; ++attempt) {
        const double a = o_.tsai_rotation_deg * kDeg;
        Eigen::Isometry3d pivot = pose(uniform(-a, a), uniform(-a, a), uniform(-a, a), Eigen::Vector3d::Zero());
        pivot.translation() = Eigen::Vector3d(0, 0, uniform(-o_.tsai_translation_mm, o_.tsai_translation_mm));
        T_base_tip = T_base_tip0 * to_rcm * pivot * to_rcm.inverse();
        T_cam_world = (T_world_ecmbase_ * T_base_tip * T_ecmtip_cam_).inverse();
        if (in_view(T_cam_world, o_.board_marker_mm)) break;
        if (attempt > 1000) throw std::invalid_argument("dVRK simulation: the Tsai motions lose the board marker");
      }
      split(noisy_pose(T_base_tip), Rg, tg);
      split(observe(T_cam_world, o_.board_marker_mm, o_.board_depth_samples, o_.marker_views), Rc, tc);
    }
    cv::Mat R, t;
    cv::calibrateHandEye(Rg, tg, Rc, tc, R, t, cv::CALIB_HAND_EYE_TSAI);
    return join(R, t);
  }

  // Executes a commanded base-frame position: where the tip really goes, in the world.
  Eigen::Vector3d execute(int k, const Eigen::Vector3d& commanded_base) {
    return T_world_psm_[k] * (commanded_base + noise3(o_.repeatability_mm));
  }

  ErrorStats grasping(const Eigen::Isometry3d (&T_psm_cam)[2]) {
    std::vector<double> e;
    for (int gx = -1; gx <= 1; ++gx)
      for (int gy = -1; gy <= 1; ++gy) {
        const Eigen::Vector3d ring(30.0 * gx, 30.0 * gy, 0.0);
        for (int rep = 0; rep < o_.grasp_repetitions; ++rep)
          for (int k = 0; k < 2; ++k) {
            const Eigen::Vector3d seen = measure_point(T_world_cam_.inverse() * ring, o_.ring_depth_samples);
            e.push_back((execute(k, T_psm_cam[k] * seen) - ring).norm());
          }
      }
    return error_stats(e);
  }

  ErrorStats dual_arm(const Eigen::Isometry3d (&T_psm_world)[2], int radius) {
    std::vector<Eigen::Vector3d> d;
    for (int plane = 0; plane < 18; ++plane)
      for (int step = 0; step < 36; ++step) {
        const double a = plane * 10 * kDeg, b = step * 10 * kDeg;
        const Eigen::Vector3d in_xz(radius * std::cos(b), 0, radius * std::sin(b));
        const Eigen::Vector3d w = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) * in_xz + Eigen::Vector3d(0, 0, 45);
        d.push_back(execute(0, T_psm_world[0] * w) - execute(1, T_psm_world[1] * w));
      }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& v : d) mean += v;
    mean /= static_cast<double>(d.size());
    std::vector<double> e;
    for (const auto& v : d) e.push_back((v - mean).norm());
    return error_stats(e);
  }

  ErrorStats spiral(const Eigen::Isometry3d& T_psm_cam, const Eigen::Isometry3d& T_psm_world) {
    const Eigen::Isometry3d T_world_psm = T_psm_world.inverse();
    const Eigen::Isometry3d T_world_cam_est = T_world_psm * T_psm_cam;
    std::vector<double> e;
    const double kappa = 60.0, omega = 3 * 2 * M_PI;  // t in [0, 1]: radius and height up to 60 mm, 3 turns
    for (int i = 0; i < o_.spiral_points; ++i) {
      const double t = static_cast<double>(i) / std::max(1, o_.spiral_points - 1);
      const Eigen::Vector3d w(kappa * t * std::cos(omega * t), kappa * t * std::sin(omega * t), kappa * t);
      const Eigen::Vector3d commanded = T_psm_world * w;
      const Eigen::Vector3d actual_world = execute(0, commanded);
      const Eigen::Vector3d kinematics = T_world_psm * (T_world_psm_[0].inverse() * actual_world);
      const Eigen::Vector3d camera =
          T_world_cam_est * measure_point(T_world_cam_.inverse() * actual_world, o_.marker_depth_samples);
      e.push_back((kinematics - camera).norm());
    }
    return error_stats(e);
  }

  DvrkSimulationOptions o_;
  std::mt19937_64 rng_;
  cv::Mat K_;
  Eigen::Isometry3d T_world_cam_, T_ecmtip_cam_, T_world_ecmbase_, T_ecmbase_ecmtip_;
  Eigen::Isometry3d T_world_psm_[2];
};

struct ThesisRow {
  double max, mean, std;
};

std::string row(const std::string& label, const ErrorStats& s, const ThesisRow* thesis) {
  char buf[200];
  if (thesis)
    std::snprintf(buf, sizeof buf, "  %-16s %8.2f %8.2f %8.2f    | %8.2f %8.2f %8.2f\n", label.c_str(), s.max, s.mean,
                  s.std, thesis->max, thesis->mean, thesis->std);
  else
    std::snprintf(buf, sizeof buf, "  %-16s %8.2f %8.2f %8.2f    |        -        -        -\n", label.c_str(), s.max,
                  s.mean, s.std);
  return buf;
}

}  // namespace

const std::vector<std::string>& dvrk_methods() {
  static const std::vector<std::string> names = {"point", "point_umeyama", "tsai"};
  return names;
}

ErrorStats error_stats(const std::vector<double>& e) {
  ErrorStats s;
  s.count = static_cast<int>(e.size());
  if (e.empty()) return s;
  double sum = 0, sum2 = 0;
  for (double v : e) sum += v, s.max = std::max(s.max, v);
  s.mean = sum / static_cast<double>(e.size());
  for (double v : e) sum2 += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(sum2 / static_cast<double>(e.size()));
  return s;
}

DvrkSimulationResult simulate_dvrk(const DvrkSimulationOptions& o) {
  if (o.board_dots < 3) throw std::invalid_argument("dVRK simulation: board_dots must be at least 3");
  if (o.tsai_poses < 3) throw std::invalid_argument("dVRK simulation: Tsai needs at least 3 poses");
  if (o.robot_noise_mm < 0 || o.robot_rotation_noise_deg < 0 || o.repeatability_mm < 0 || o.depth_noise < 0 ||
      o.pixel_noise_px < 0)
    throw std::invalid_argument("dVRK simulation: noise levels must not be negative");
  if (o.marker_views < 1) throw std::invalid_argument("dVRK simulation: marker_views must be at least 1");
  if (!(o.camera_distance_mm > 0) || !(o.board_radius_mm > 0) || !(o.above_mm > 0) || !(o.board_marker_mm > 0) ||
      !(o.ecm_rcm_mm >= 0) || !(o.tsai_rotation_deg > 0) || !(o.tsai_translation_mm >= 0))
    throw std::invalid_argument("dVRK simulation: distances and sizes must be positive");
  return Simulator(o).run();
}

std::string DvrkSimulationResult::tables() const {
  static const std::map<std::string, std::string> labels = {
      {"point", "point (thesis)"}, {"point_umeyama", "point+Umeyama"}, {"tsai", "Tsai"}};
  const ThesisRow grasp_point{1.07, 0.53, 0.15}, grasp_tsai{3.17, 1.83, 0.33};
  const ThesisRow spiral_point{11.76, 4.71, 0.89}, spiral_tsai{20.85, 16.41, 1.21};
  const std::map<int, ThesisRow> dual = {
      {10, {0.61, 0.11, 0.06}}, {20, {0.37, 0.13, 0.08}}, {30, {0.51, 0.14, 0.10}}, {40, {0.62, 0.16, 0.11}}};
  std::ostringstream ss;
  const char* head = "  method               max     mean      std    |   thesis: max     mean      std (mm)\n";
  ss << "Table 3.2 - localization and grasping (9 locations x repetitions x 2 PSMs), mm\n" << head;
  for (const auto& [name, m] : methods)
    ss << row(labels.at(name), m.grasping, name == "point" ? &grasp_point : name == "tsai" ? &grasp_tsai : nullptr);
  ss << "\nTable 3.3 - dual-arm circles: deviation of PSM1-PSM2 from its mean, mm\n" << head;
  for (const auto& [name, m] : methods)
    for (const auto& [radius, s] : m.dual_arm)
      ss << row(labels.at(name) + " r=" + std::to_string(radius), s, name == "point" ? &dual.at(radius) : nullptr);
  ss << "\nTable 3.4 - spiral 2D/3D projection: |kinematics - camera|, mm\n" << head;
  for (const auto& [name, m] : methods)
    ss << row(labels.at(name), m.spiral, name == "point" ? &spiral_point : name == "tsai" ? &spiral_tsai : nullptr);
  ss << "\nCalibration errors against the simulated truth\n"
        "  method           ECM hand-eye (deg, mm)   PSM1 base-camera (deg, mm)\n";
  for (const auto& [name, m] : methods) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "  %-16s %8.3f %8.2f          %8.3f %8.2f\n", labels.at(name).c_str(),
                  m.ecm_handeye_rotation_deg, m.ecm_handeye_translation_mm, m.psm1_base_rotation_deg,
                  m.psm1_base_translation_mm);
    ss << buf;
  }
  return ss.str();
}

std::map<std::string, double> dvrk_figures(const DvrkMethodResult& m) {
  std::map<std::string, double> f;
  const auto stats = [&](const std::string& prefix, const ErrorStats& s) {
    f[prefix + "_max_mm"] = s.max;
    f[prefix + "_mean_mm"] = s.mean;
    f[prefix + "_std_mm"] = s.std;
  };
  stats("grasping", m.grasping);
  for (const auto& [radius, s] : m.dual_arm) stats("dual_r" + std::to_string(radius), s);
  stats("spiral", m.spiral);
  f["ecm_handeye_rotation_deg"] = m.ecm_handeye_rotation_deg;
  f["ecm_handeye_translation_mm"] = m.ecm_handeye_translation_mm;
  f["psm1_base_rotation_deg"] = m.psm1_base_rotation_deg;
  f["psm1_base_translation_mm"] = m.psm1_base_translation_mm;
  return f;
}

DvrkSeedSummary simulate_dvrk_seeds(const DvrkSimulationOptions& options, int seeds) {
  if (seeds < 1) throw std::invalid_argument("dVRK simulation: at least one seed");
  std::map<std::string, std::map<std::string, std::vector<double>>> values;
  for (int i = 0; i < seeds; ++i) {
    DvrkSimulationOptions o = options;
    o.seed = options.seed + static_cast<std::uint64_t>(i);
    for (const auto& [name, m] : simulate_dvrk(o).methods)
      for (const auto& [key, v] : dvrk_figures(m)) values[name][key].push_back(v);
  }
  DvrkSeedSummary summary;
  summary.first_seed = options.seed;
  summary.seeds = seeds;
  for (const auto& [name, figures] : values)
    for (const auto& [key, v] : figures) summary.methods[name][key] = error_stats(v);
  return summary;
}

std::string DvrkSeedSummary::tables() const {
  static const std::map<std::string, std::string> labels = {
      {"point", "point (thesis)"}, {"point_umeyama", "point+Umeyama"}, {"tsai", "Tsai"}};
  const std::map<std::string, std::map<std::string, ThesisRow>> thesis = {
      {"point",
       {{"grasping", {1.07, 0.53, 0.15}},
        {"dual_r10", {0.61, 0.11, 0.06}},
        {"dual_r20", {0.37, 0.13, 0.08}},
        {"dual_r30", {0.51, 0.14, 0.10}},
        {"dual_r40", {0.62, 0.16, 0.11}},
        {"spiral", {11.76, 4.71, 0.89}}}},
      {"tsai", {{"grasping", {3.17, 1.83, 0.33}}, {"spiral", {20.85, 16.41, 1.21}}}}};
  std::ostringstream ss;
  ss << "Over " << seeds << " seeds (" << first_seed << ".." << first_seed + static_cast<std::uint64_t>(seeds) - 1
     << "): each run's max / mean / std, as mean +- std over the seeds (mm)\n"
     << "  test       method                 max            mean             std   | thesis max mean std\n";
  for (const char* test_name : {"grasping", "dual_r10", "dual_r20", "dual_r30", "dual_r40", "spiral"})
    for (const auto& name : dvrk_methods()) {
      const std::string test = test_name;
      const auto& f = methods.at(name);
      char buf[240];
      const auto ms = [&](const std::string& k, char* out, std::size_t n) {
        const ErrorStats& s = f.at(test + "_" + k + "_mm");
        std::snprintf(out, n, "%6.2f +- %5.2f", s.mean, s.std);
      };
      char mx[32], mn[32], sd[32];
      ms("max", mx, sizeof mx);
      ms("mean", mn, sizeof mn);
      ms("std", sd, sizeof sd);
      std::string t = "-";
      if (thesis.count(name) && thesis.at(name).count(test)) {
        const ThesisRow& r = thesis.at(name).at(test);
        char tb[64];
        std::snprintf(tb, sizeof tb, "%.2f %.2f %.2f", r.max, r.mean, r.std);
        t = tb;
      }
      std::snprintf(buf, sizeof buf, "  %-10s %-16s %s  %s  %s  | %s\n", test.c_str(), labels.at(name).c_str(), mx, mn,
                    sd, t.c_str());
      ss << buf;
    }
  ss << "  calibration vs truth     ECM hand-eye deg        mm      PSM1 base-camera deg        mm\n";
  for (const auto& name : dvrk_methods()) {
    const auto& f = methods.at(name);
    char buf[240];
    std::snprintf(buf, sizeof buf, "  %-16s %6.3f +- %5.3f %6.2f +- %5.2f    %6.3f +- %5.3f %6.2f +- %5.2f\n",
                  labels.at(name).c_str(), f.at("ecm_handeye_rotation_deg").mean, f.at("ecm_handeye_rotation_deg").std,
                  f.at("ecm_handeye_translation_mm").mean, f.at("ecm_handeye_translation_mm").std,
                  f.at("psm1_base_rotation_deg").mean, f.at("psm1_base_rotation_deg").std,
                  f.at("psm1_base_translation_mm").mean, f.at("psm1_base_translation_mm").std);
    ss << buf;
  }
  return ss.str();
}

}  // namespace mspipe::calibration

// The breathing model fitted to rays (breathing/ray_breathing_fit.hpp) on a
// known answer: tissue points moving as eq. 7.1 seen by a monocular camera
// that moves as a pivoting endoscope, with pixel noise and with the noise of
// the arm's measured poses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "breathing/ray_breathing_fit.hpp"

namespace mspipe::slam {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFocalPx = 500.0;

struct TruePoint {
  Eigen::Vector3d centre, direction;
  double amplitude = 0.0, phase = 0.0;
  Eigen::Vector3d at(double f, double t) const {
    return centre + direction * amplitude * std::sin(2 * kPi * f * t + phase);
  }
};

struct Scene {
  double frequency_hz = 0.25;
  std::vector<TruePoint> points;
};

// Tissue 60 mm below the port: `breathing` points moving 2-5 mm, mostly along
// the tissue's normal (tilted up to 25 deg), all in one phase (eq. 7.1: the
// patient's breathing); `still` points that never move.
Scene make_scene(int breathing, int still, double frequency_hz, double max_amplitude, std::uint64_t seed) {
  Scene s;
  s.frequency_hz = frequency_hz;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < breathing + still; ++i) {
    TruePoint p;
    p.centre = Eigen::Vector3d(0.02 * u(rng), 0.016 * u(rng), 0.002 * u(rng));
    if (i < breathing) {
      const double tilt = 25.0 * kPi / 180.0 * std::abs(u(rng)), azimuth = kPi * u(rng);
      p.direction =
          Eigen::Vector3d(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
      p.amplitude = 0.5 * max_amplitude * (1.4 + 0.6 * u(rng));  // 0.4 to 1.0 of the largest
      p.phase = 0.7;
    } else {
      p.direction = Eigen::Vector3d::UnitZ();
    }
    s.points.push_back(p);
  }
  return s;
}

// The endoscope: its tip circles slowly 60 mm above the tissue, looking down,
// pivoting about a port 150 mm above (so its view turns as it moves); 30 Hz.
Eigen::Isometry3d endoscope_pose(double t) {
  const Eigen::Vector3d tip(0.012 * std::sin(2 * kPi * 0.07 * t), 0.009 * std::sin(2 * kPi * 0.11 * t + 1.0), 0.06);
  const Eigen::Vector3d port(0.0, 0.0, 0.15);
  const Eigen::Vector3d z = (tip - port).normalized();  // the optical axis, from the port through the tip
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  Eigen::Matrix3d R;
  R << x, z.cross(x), z;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = tip;
  return T;
}

struct Noise {
  double pixel = 0.5;              ///< px
  double arm_translation = 2e-4;   ///< m, per axis
  double arm_rotation_deg = 0.05;  ///< per axis
};

// Every point observed in `frames` frames at 30 Hz (a random 15 % missed),
// the rays from the true motion with pixel noise, the camera poses as the arm
// measures them (noisy).
RayTracks observe(const Scene& s, int frames, const Noise& noise, std::uint64_t seed,
                  std::vector<RayFrame>* measured = nullptr) {
  RayTracks tracks;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < frames; ++k) {
    const double t = 3.0 + k / 30.0;
    const Eigen::Isometry3d T_true = endoscope_pose(t);
    Eigen::Isometry3d T_arm = T_true;
    T_arm.translation() += noise.arm_translation * Eigen::Vector3d(n(rng), n(rng), n(rng));
    const double r = noise.arm_rotation_deg * kPi / 180.0;
    T_arm.linear() = T_arm.linear() * (Eigen::AngleAxisd(r * n(rng), Eigen::Vector3d::UnitX()) *
                                       Eigen::AngleAxisd(r * n(rng), Eigen::Vector3d::UnitY()) *
                                       Eigen::AngleAxisd(r * n(rng), Eigen::Vector3d::UnitZ()))
                                          .toRotationMatrix();
    if (measured) measured->push_back({T_arm, noise.arm_translation, r});
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      if (u(rng) < 0.15) continue;
      const Eigen::Vector3d X = T_true.inverse() * s.points[i].at(s.frequency_hz, t);
      RayObservation o;
      o.t = t;
      o.T_world_camera = T_arm;
      o.sigma = noise.pixel / kFocalPx;
      o.xn = X.head<2>() / X.z() + o.sigma * Eigen::Vector2d(n(rng), n(rng));
      o.frame = measured ? k : -1;
      tracks[100 + i].push_back(o);
    }
  }
  return tracks;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Errors {
  double rate_relative = 0, amplitude_relative_median = 0, direction_deg_median = 0, centre_mm_median = 0;
  int breathing_found = 0, breathing_true = 0, still_called_breathing = 0;
  double still_amplitude_max = 0;
};

Errors compare(const Scene& s, const BreathingModel& m, int breathing) {
  Errors e;
  e.rate_relative = std::abs(m.frequency_hz - s.frequency_hz) / s.frequency_hz;
  std::vector<double> amp, dir, centre;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const BreathingPoint* p = m.find(100 + i);
    if (p == nullptr) continue;
    const TruePoint& t = s.points[i];
    if (static_cast<int>(i) < breathing) {
      ++e.breathing_true;
      if (!p->breathing) continue;
      ++e.breathing_found;
      amp.push_back(std::abs(p->amplitude - t.amplitude) / t.amplitude);
      dir.push_back(std::acos(std::min(1.0, std::abs(p->direction.dot(t.direction)))) * 180.0 / kPi);
      centre.push_back(1e3 * (p->centre - t.centre).norm());
    } else {
      if (p->breathing) ++e.still_called_breathing;
      e.still_amplitude_max = std::max(e.still_amplitude_max, p->amplitude);
      centre.push_back(1e3 * (p->centre - t.centre).norm());
    }
  }
  e.amplitude_relative_median = median(amp);
  e.direction_deg_median = median(dir);
  e.centre_mm_median = median(centre);
  return e;
}

// 12 and 20 breaths per minute, 2 and 10 mm (issue 26's corners), 12 s.
TEST(RayBreathingFit, RecoversAKnownMotionFromNoisyRaysAndNoisyArmPoses) {
  for (const double per_minute : {12.0, 20.0}) {
    for (const double amplitude : {0.002, 0.010}) {
      const Scene s = make_scene(30, 10, per_minute / 60.0, amplitude, 11);
      const RayTracks tracks = observe(s, 360, Noise{}, 12);
      const BreathingModel m = fit_breathing_model_from_rays(tracks);
      ASSERT_TRUE(m.valid) << m.reason;
      const Errors e = compare(s, m, 30);
      std::printf(
          "%.0f/min, %.0f mm: rate %.2f %% off, amplitude %.1f %% (median), direction %.1f deg, centre %.2f mm, "
          "breathing %d/%d found, still called breathing %d; rays %.3f mm from the fit, %.3f mm if static\n",
          per_minute, 1e3 * amplitude, 100 * e.rate_relative, 100 * e.amplitude_relative_median, e.direction_deg_median,
          e.centre_mm_median, e.breathing_found, e.breathing_true, e.still_called_breathing, 1e3 * m.residual_rms_3d,
          1e3 * m.static_rms_3d);
      EXPECT_LT(e.rate_relative, 0.02);
      EXPECT_LT(e.amplitude_relative_median, 0.10);
      EXPECT_LT(e.direction_deg_median, 10.0);
      EXPECT_GE(e.breathing_found, 27);
      EXPECT_EQ(e.still_called_breathing, 0);
      EXPECT_EQ(e.still_amplitude_max, 0.0);
      // Down to the noise: a ray 60 mm long is moved sideways by the arm's
      // position noise (two axes), its rotation noise and the pixel noise.
      const Noise noise;
      const double depth = 0.06, rotation = noise.arm_rotation_deg * kPi / 180.0;
      const double floor =
          std::sqrt(2.0 * (noise.arm_translation * noise.arm_translation + std::pow(rotation * depth, 2) +
                           std::pow(noise.pixel / kFocalPx * depth, 2)));
      EXPECT_LT(m.residual_rms_3d, 1.1 * floor) << "the noise alone leaves " << floor << " m";
      EXPECT_LT(m.residual_rms_3d, 0.8 * m.static_rms_3d);
    }
  }
}

// An arm's pose is off by a millimetre and 0.2 deg per frame (the synthetic
// scene's kinematic noise): taken as exact, the rays then wander by six pixels
// and the fit is lost; with each frame's pose corrected within that noise
// (RayFrame) the image pins the poses and the fit recovers the motion.
TEST(RayBreathingFit, AMillimetreOfArmPoseNoiseIsCorrectedFrameByFrame) {
  Noise noise;
  noise.arm_translation = 1e-3;
  noise.arm_rotation_deg = 0.2;
  for (const double per_minute : {12.0, 20.0}) {
    const Scene s = make_scene(150, 50, per_minute / 60.0, 0.004, 21);
    std::vector<RayFrame> frames;
    const RayTracks tracks = observe(s, 360, noise, 22, &frames);
    RayTracks as_exact = tracks;
    for (auto& [id, rays] : as_exact)
      for (RayObservation& o : rays) o.frame = -1;
    const BreathingModel corrected = fit_breathing_model_from_rays(tracks, {}, frames);
    const BreathingModel uncorrected = fit_breathing_model_from_rays(as_exact);
    ASSERT_TRUE(corrected.valid) << corrected.reason;
    const Errors e = compare(s, corrected, 150);
    const Errors u = uncorrected.valid ? compare(s, uncorrected, 150) : Errors{};
    std::printf(
        "%.0f/min, 4 mm, arm noise 1 mm / 0.2 deg: corrected: rate %.2f %% off, amplitude %.1f %% (median), "
        "breathing %d/%d found, still called breathing %d (largest amplitude %.3f mm); poses as exact: %s, "
        "amplitude %.1f %%, %d found\n",
        per_minute, 100 * e.rate_relative, 100 * e.amplitude_relative_median, e.breathing_found, e.breathing_true,
        e.still_called_breathing, 1e3 * e.still_amplitude_max, uncorrected.valid ? "valid" : uncorrected.reason.c_str(),
        100 * u.amplitude_relative_median, u.breathing_found);
    EXPECT_LT(e.rate_relative, 0.02);
    EXPECT_LT(e.amplitude_relative_median, 0.10);
    EXPECT_GE(e.breathing_found, 140);
    EXPECT_LE(e.still_called_breathing, 2);
    EXPECT_TRUE(!uncorrected.valid || u.amplitude_relative_median > 2 * e.amplitude_relative_median ||
                u.breathing_found < 100)
        << "the correction must matter at this noise";
  }
}

// A motion slower than the band (3 per minute, like an arm's drifting bias
// seen as a common motion of every point) is not taken for breathing at the
// band's lowest rate.
TEST(RayBreathingFit, AMotionBelowTheBandIsNotBreathing) {
  const Scene s = make_scene(30, 10, 0.05, 0.004, 13);
  const BreathingModel m = fit_breathing_model_from_rays(observe(s, 360, Noise{}, 14));
  EXPECT_FALSE(m.valid) << m.rate_per_minute() << " breaths/min";
  EXPECT_NE(m.reason.find("band's edge"), std::string::npos) << m.reason;
  for (const BreathingPoint& p : m.points) EXPECT_FALSE(p.breathing) << p.id;
}

TEST(RayBreathingFit, StaticTissueGetsZeroAmplitudeAndItsPositions) {
  const Scene s = make_scene(0, 30, 0.25, 0.0, 5);
  const BreathingModel m = fit_breathing_model_from_rays(observe(s, 360, Noise{}, 6));
  EXPECT_FALSE(m.valid);
  EXPECT_NE(m.reason.find("no point moves periodically"), std::string::npos) << m.reason;
  ASSERT_EQ(m.points.size(), 30u);
  for (const BreathingPoint& p : m.points) {
    EXPECT_FALSE(p.breathing) << p.id;
    EXPECT_EQ(p.amplitude, 0.0) << p.id;
  }
  // Triangulated from rays of noisy poses: within a millimetre at 60 mm.
  EXPECT_LT(compare(s, m, 0).centre_mm_median, 1.0);
}

TEST(RayBreathingFit, PointsTheRaysCannotPlaceAreLeftOut) {
  // A camera that never moves sees every point along one ray: no depth.
  const Scene s = make_scene(5, 5, 0.25, 0.004, 3);
  RayTracks tracks;
  for (std::size_t i = 0; i < s.points.size(); ++i)
    for (int k = 0; k < 100; ++k) {
      RayObservation o;
      o.t = k / 30.0;
      o.T_world_camera = endoscope_pose(0.0);
      const Eigen::Vector3d X = o.T_world_camera.inverse() * s.points[i].centre;
      o.xn = X.head<2>() / X.z();
      tracks[i].push_back(o);
    }
  const BreathingModel m = fit_breathing_model_from_rays(tracks);
  EXPECT_FALSE(m.valid);
  EXPECT_TRUE(m.points.empty());
  EXPECT_NE(m.reason.find("spread"), std::string::npos) << m.reason;
}

TEST(RayBreathingFit, BadOptionsAndObservationsSayWhich) {
  RayBreathingFitOptions o;
  o.min_observations = 3;
  EXPECT_NE(o.validate().find("min_observations = 3"), std::string::npos);
  o = {};
  o.max_frequency_hz = 0.05;
  EXPECT_NE(o.validate().find("max_frequency_hz = 0.05"), std::string::npos);
  EXPECT_THROW(fit_breathing_model_from_rays({}, o), std::invalid_argument);
  RayTracks tracks;
  tracks[7].resize(3);
  tracks[7][2].sigma = 0.0;
  try {
    fit_breathing_model_from_rays(tracks);
    ADD_FAILURE() << "a zero sigma was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("point 7, observation 2"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fit_breathing_model_from_rays({}).valid);
  tracks[7][2].sigma = 1e-3;
  tracks[7][1].frame = 4;
  try {
    fit_breathing_model_from_rays(tracks, {}, std::vector<RayFrame>(2));
    ADD_FAILURE() << "an observation of a frame not given was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("frame 4 is not one of the 2 frames"), std::string::npos) << e.what();
  }
  std::vector<RayFrame> bad(5);
  bad[3].translation_sigma = 0.0;
  try {
    fit_breathing_model_from_rays(tracks, {}, bad);
    ADD_FAILURE() << "a zero sigma of a frame was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("frame 3: translation_sigma 0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mspipe::slam

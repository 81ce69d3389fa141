#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include <opencv2/imgcodecs.hpp>

#include "breathing/breathing_model.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::slam {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct TruePoint {
  Eigen::Vector3d centre, direction;
  double amplitude, phase;
};

// Tracks of points moving as eq. 7.1 with known parameters, plus Gaussian
// noise per axis; `dt` sampling with a random subset of samples dropped.
BreathingTracks known_tracks(const std::vector<TruePoint>& truth, double f, double duration, double dt, double noise,
                             std::uint64_t seed) {
  BreathingTracks tracks;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    BreathingTrack& tr = tracks[100 + i];
    for (double t = 5.0; t < 5.0 + duration; t += dt) {
      if (u(rng) < 0.15) continue;  // not tracked in this frame
      const TruePoint& p = truth[i];
      tr.add(t, p.centre + p.direction * p.amplitude * std::sin(2 * kPi * f * t + p.phase) +
                    Eigen::Vector3d(n(rng), n(rng), n(rng)));
    }
  }
  return tracks;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / kPi;
}

double phase_error(double a, double b) { return std::abs(std::remainder(a - b, 2 * kPi)); }

TEST(BreathingModel, RecoversKnownParametersFromNoisyTracks) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<TruePoint> truth;
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(0.3 * u(rng), 0.3 * u(rng), 1.0).normalized();
    truth.push_back(
        {Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.05, dir, 0.002 + 0.006 * (0.5 + 0.5 * u(rng)), kPi * u(rng)});
  }
  const double f = 0.27;  // 16.2 breaths per minute
  const BreathingTracks tracks = known_tracks(truth, f, 12.0, 1.0 / 30, 0.0005, 2);
  const BreathingModel model = fit_breathing_model(tracks);
  ASSERT_TRUE(model.valid) << model.reason;
  EXPECT_EQ(model.breathing_points, 40);
  EXPECT_NEAR(model.frequency_hz, f, 0.002 * f);
  EXPECT_NEAR(model.rate_per_minute(), 16.2, 0.05);
  EXPECT_NEAR(model.periodogram_peak_hz, f, 0.02) << "the start from the periodogram";
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const BreathingPoint* p = model.find(100 + i);
    ASSERT_NE(p, nullptr);
    EXPECT_TRUE(p->breathing);
    EXPECT_NEAR(p->amplitude, truth[i].amplitude, 0.06 * truth[i].amplitude) << i;
    EXPECT_LT(angle_deg(p->direction, truth[i].direction), 3.0) << i;
    // The direction's sign is free; the phase follows it.
    const double phase = p->direction.dot(truth[i].direction) > 0 ? truth[i].phase : truth[i].phase + kPi;
    EXPECT_LT(phase_error(p->phase, phase), 0.05) << i;
    EXPECT_LT((p->centre - truth[i].centre).norm(), 0.0005) << i;
    // Prediction at a time outside the tracks.
    const double t = 30.3;
    const Eigen::Vector3d expect =
        truth[i].centre + truth[i].direction * truth[i].amplitude * std::sin(2 * kPi * f * t + truth[i].phase);
    EXPECT_LT((*model.predict(100 + i, t) - expect).norm(), 0.0008) << i;
  }
  // The residual is the noise (0.5 mm per axis: 0.5 mm along u, 0.87 mm in 3-D).
  EXPECT_NEAR(model.residual_rms, 0.0005, 0.0001);
  EXPECT_NEAR(model.residual_rms_3d, 0.0005 * std::sqrt(3.0), 0.0002);
  EXPECT_GT(model.static_rms_3d, 3 * model.residual_rms_3d);
  EXPECT_FALSE(model.predict(7, 1.0).has_value());
}

// Jumps like those a SLAM's loop closure makes (Fig. 7.1c): the Huber loss
// keeps the fit on the breathing.
TEST(BreathingModel, RobustToJumpsInTheTracks) {
  std::vector<TruePoint> truth;
  for (int i = 0; i < 10; ++i)
    truth.push_back({Eigen::Vector3d(0.01 * i, 0, 0), Eigen::Vector3d::UnitZ(), 0.004, 0.3 * i});
  BreathingTracks tracks = known_tracks(truth, 0.22, 15.0, 1.0 / 20, 0.0003, 3);
  for (auto& [id, tr] : tracks)
    for (std::size_t j = tr.t.size() * 2 / 3; j < tr.t.size() * 2 / 3 + 8; ++j) tr.p[j].z() += 0.01;
  const BreathingModel model = fit_breathing_model(tracks);
  ASSERT_TRUE(model.valid) << model.reason;
  BreathingModelOptions plain;
  plain.robust_loss = false;
  const BreathingModel least_squares = fit_breathing_model(tracks, plain);
  double worst_robust = 0, worst_plain = 0;
  for (std::size_t k = 0; k < model.points.size(); ++k) {
    worst_robust = std::max(worst_robust, std::abs(model.points[k].amplitude - 0.004));
    worst_plain = std::max(worst_plain, std::abs(least_squares.points[k].amplitude - 0.004));
  }
  EXPECT_LT(worst_robust, 0.5 * worst_plain) << "the robust loss should help";
  EXPECT_NEAR(model.frequency_hz, 0.22, 0.004);
  for (const BreathingPoint& p : model.points) EXPECT_NEAR(p.amplitude, 0.004, 0.0004) << p.id;
}

TEST(BreathingModel, StaticPointsAreNotBreathing) {
  BreathingTracks tracks;
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0.0, 0.0005);
  for (std::uint64_t id = 0; id < 50; ++id)
    for (int k = 0; k < 300; ++k)
      tracks[id].add(k / 30.0, Eigen::Vector3d(0.01 * id, 0.02, 0.08) + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  const BreathingModel model = fit_breathing_model(tracks);
  EXPECT_FALSE(model.valid);
  EXPECT_NE(model.reason.find("no point moves periodically in [0.1, 0.6] Hz"), std::string::npos) << model.reason;
  ASSERT_EQ(model.points.size(), 50u);
  for (const BreathingPoint& p : model.points) {
    EXPECT_FALSE(p.breathing);
    EXPECT_LT((*model.predict(p.id, 3.0) - Eigen::Vector3d(0.01 * p.id, 0.02, 0.08)).norm(), 0.0003);
    EXPECT_NEAR(p.rms, 0.0005 * std::sqrt(3.0), 0.0002);
  }
  const BreathingModel few =
      fit_breathing_model({{1, BreathingTrack{{0, 1}, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}}}});
  EXPECT_FALSE(few.valid);
  EXPECT_EQ(few.reason, "no track has at least 20 samples");
}

// The synthetic endoscope's breathing ground truth (its `points` output:
// deformed positions of fixed vertices): 300 frames at 30 Hz, 1 mm noise per
// axis added. Vertices near the cavity walls barely move (weight ~0).
TEST(BreathingModel, SyntheticSceneBreathingGroundTruth) {
  synthetic::BreathingOptions breathing;
  breathing.enabled = true;
  breathing.amplitude_m = 0.006;
  breathing.direction = Eigen::Vector3d(0.3, 0.2, 1.0);
  breathing.phase_rad = 0.7;
  // The scene's deformation is what the endoscope's `points` output holds (checked on one frame).
  synthetic::SyntheticEndoscopeOptions so = synthetic::SyntheticEndoscopeOptions::ideal();
  so.breathing = breathing;
  so.gt_points = 600;
  so.instruments = 0;
  const synthetic::SyntheticEndoscope gen(so);
  const std::vector<int> ids = gen.gt_point_ids();
  std::vector<Eigen::Vector3f> vertices;
  const synthetic::SyntheticSample s0 = gen.render(17);
  gen.scene().deform(gen.timestamp(17), gen.phase_noise(17), vertices);
  ASSERT_EQ(s0.points.points->size(), ids.size());
  for (std::size_t j = 0; j < ids.size(); ++j) {
    const auto& q = s0.points.points->at(j);
    ASSERT_LT((Eigen::Vector3f(q.x, q.y, q.z) - vertices[static_cast<std::size_t>(ids[j])]).norm(), 1e-7f);
  }
  for (const double rate_hz : {0.2, 0.3}) {  // 12 and 18 breaths per minute
    synthetic::SceneOptions scene_options;
    scene_options.breathing = breathing;
    scene_options.breathing.rate_hz = rate_hz;
    const synthetic::Scene scene(scene_options);
    BreathingTracks tracks;
    std::mt19937_64 rng(5);
    std::normal_distribution<double> n(0.0, 0.001);
    for (int k = 0; k < 300; ++k) {
      const double t = k / 30.0;
      scene.deform(t, 0.0, vertices);
      for (std::size_t j = 0; j < ids.size(); ++j)
        tracks[j].add(
            t, vertices[static_cast<std::size_t>(ids[j])].cast<double>() + Eigen::Vector3d(n(rng), n(rng), n(rng)));
    }
    const BreathingModel model = fit_breathing_model(tracks);
    ASSERT_TRUE(model.valid) << model.reason;
    EXPECT_NEAR(model.frequency_hz, rate_hz, 0.02 * rate_hz) << "rate " << rate_hz;
    int checked = 0, static_ok = 0, statics = 0;
    for (const BreathingPoint& p : model.points) {
      const double true_amplitude = scene.weights()[static_cast<std::size_t>(ids[p.id])] * breathing.amplitude_m;
      if (true_amplitude >= 0.002) {  // twice the noise: clearly breathing
        ASSERT_TRUE(p.breathing) << p.id;
        EXPECT_NEAR(p.amplitude, true_amplitude, 0.1 * true_amplitude) << p.id;
        EXPECT_LT(angle_deg(p.direction, breathing.direction), 10.0) << p.id;
        ++checked;
      } else if (true_amplitude < 0.0002) {
        ++statics;
        static_ok += !p.breathing;
      }
    }
    EXPECT_GT(checked, 100);
    ASSERT_GT(statics, 20);
    EXPECT_GE(static_ok, statics * 95 / 100) << static_ok << "/" << statics;
    EXPECT_LT(model.residual_rms_3d, model.static_rms_3d);
  }
}

TEST(BreathingModel, PlotOfMeasuredAgainstFitted) {
  std::vector<TruePoint> truth;
  for (int i = 0; i < 6; ++i)
    truth.push_back({Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 0.001 * (i + 1), 0.5 * i});
  const BreathingTracks tracks = known_tracks(truth, 0.25, 10.0, 1.0 / 15, 0.0003, 6);
  const BreathingModel model = fit_breathing_model(tracks);
  ASSERT_TRUE(model.valid);
  const auto dir = std::filesystem::temp_directory_path() / "mspipe_breathing_plot_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "fit.png").string();
  write_breathing_plot(path, model, tracks, 3);
  const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.size(), cv::Size(900, 700));
  int red = 0, blue = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
      red += c[2] > 180 && c[1] < 80 && c[0] < 80;
      blue += c[0] > 150 && c[2] < 80;
    }
  EXPECT_GT(red, 1000);   // three fitted curves
  EXPECT_GT(blue, 1000);  // the measured dots
  std::filesystem::remove_all(dir);
  EXPECT_THROW(write_breathing_plot("/nonexistent-folder/x.png", model, tracks), std::runtime_error);
}

TEST(BreathingModel, BadOptionsAndTracksAreNamed) {
  BreathingModelOptions o;
  o.max_frequency_hz = 0.05;
  EXPECT_EQ(o.validate(), "max_frequency_hz = 0.05 must be above min_frequency_hz = 0.1");
  EXPECT_THROW(fit_breathing_model({}, o), std::invalid_argument);
  BreathingTracks bad;
  bad[3].t = {0, 1};
  bad[3].p = {Eigen::Vector3d::Zero()};
  try {
    fit_breathing_model(bad);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "breathing model: track 3 has 2 times and 1 positions");
  }
}

}  // namespace
}  // namespace mspipe::slam

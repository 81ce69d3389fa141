// eval.trajectory's library against the TUM benchmark tools' ATE on real data.
//
// Reference values: computed once with tools/tum_reference.py, an independent
// numpy re-implementation of evaluate_ate.py's conventions (associate.py with
// max_difference 0.02 s, Horn alignment by SVD; Sim(3) with the
// evaluate_ate_scale.py scale), with python3-numpy 1.24.2:
//   /usr/bin/python3 tools/tum_reference.py --data ../shared/data
// Its printout, copied here:
//   fr1_xyz rgbdslam se3:      matched 786  ate_rmse 0.013473467770  ate_mean 0.012029476392
//                              ate_median 0.011175751133  ate_max 0.034727201681  scale 1
//   fr2_desk ORB_kf_mono sim3: matched 122  ate_rmse 0.007899783266  ate_mean 0.007251459517
//                              ate_median 0.007146047753  ate_max 0.015766449931  scale 2.228343750864
//   fr2_desk ORB se3:          matched 2223 ate_rmse 0.008143967170  ate_mean 0.007514459233
//                              ate_median 0.007431565111  ate_max 0.024328989379  scale 1
//   fr1_xyz ORB_kf_mono sim3:  matched 32   ate_rmse 0.009754581899  ate_mean 0.008218698589
//                              ate_median 0.007909070260  ate_max 0.027924001734  scale 1.105622363737
#include <cctype>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "mspipe/io/tum.hpp"
#include "trajectory_metrics.hpp"

namespace mspipe::eval {
namespace {

namespace fs = std::filesystem;

const fs::path kTrajectories = fs::path(MSPIPE_SHARED_DATA) / "trajectories";
constexpr double kAteTolerance = 1e-4;  // 0.1 mm, the acceptance bound

struct Reference {
  const char* groundtruth;
  const char* estimate;
  Alignment alignment;
  std::size_t matched;
  double rmse, mean, median, max, scale;
};

class TumReference : public ::testing::TestWithParam<Reference> {};

TEST_P(TumReference, ReproducesEvaluateAte) {
  const Reference& ref = GetParam();
  const fs::path gt_file = kTrajectories / ref.groundtruth, est_file = kTrajectories / ref.estimate;
  if (!fs::exists(gt_file) || !fs::exists(est_file))
    GTEST_SKIP() << "shared data missing: " << gt_file << " or " << est_file << " (MSPIPE_SHARED_DATA)";
  TrajectoryEvalOptions options;
  options.alignment = ref.alignment;
  const TrajectoryEvaluation r =
      evaluate_trajectory(read_tum_trajectory(gt_file), read_tum_trajectory(est_file), options);
  EXPECT_EQ(r.matched, ref.matched);
  EXPECT_NEAR(r.ate.rmse, ref.rmse, kAteTolerance);
  EXPECT_NEAR(r.ate.mean, ref.mean, kAteTolerance);
  EXPECT_NEAR(r.ate.median, ref.median, kAteTolerance);
  EXPECT_NEAR(r.ate.max, ref.max, kAteTolerance);
  EXPECT_NEAR(r.scale, ref.scale, 1e-6);
  // Same conventions, so in fact far closer than the acceptance bound.
  EXPECT_NEAR(r.ate.rmse, ref.rmse, 1e-9);
  EXPECT_GT(r.tracked_fraction, 0.0);
  EXPECT_LE(r.tracked_fraction, 1.0);
  EXPECT_GT(r.rpe_translation.count, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    Trajectories, TumReference,
    ::testing::Values(Reference{"freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt", Alignment::kSE3, 786,
                                0.013473467770, 0.012029476392, 0.011175751133, 0.034727201681, 1.0},
                      Reference{"fr2_desk_groundtruth.txt", "fr2_desk_ORB_kf_mono.txt", Alignment::kSim3, 122,
                                0.007899783266, 0.007251459517, 0.007146047753, 0.015766449931, 2.228343750864},
                      Reference{"fr2_desk_groundtruth.txt", "fr2_desk_ORB.txt", Alignment::kSE3, 2223, 0.008143967170,
                                0.007514459233, 0.007431565111, 0.024328989379, 1.0},
                      Reference{"freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-ORB_kf_mono.txt", Alignment::kSim3, 32,
                                0.009754581899, 0.008218698589, 0.007909070260, 0.027924001734, 1.105622363737}),
    [](const ::testing::TestParamInfo<Reference>& param_info) {
      std::string name = param_info.param.estimate;
      name = name.substr(0, name.find('.'));
      for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return name + "_" + to_string(param_info.param.alignment);
    });

// A monocular estimate has an arbitrary scale: without Sim(3) the ATE is far worse.
TEST(TumReferenceData, MonocularNeedsSim3) {
  const fs::path gt_file = kTrajectories / "fr2_desk_groundtruth.txt";
  const fs::path est_file = kTrajectories / "fr2_desk_ORB_kf_mono.txt";
  if (!fs::exists(gt_file) || !fs::exists(est_file)) GTEST_SKIP() << "shared data missing: " << kTrajectories;
  const Trajectory gt = read_tum_trajectory(gt_file), est = read_tum_trajectory(est_file);
  TrajectoryEvalOptions options;
  options.alignment = Alignment::kSE3;
  const double se3 = evaluate_trajectory(gt, est, options).ate.rmse;
  options.alignment = Alignment::kSim3;
  const double sim3 = evaluate_trajectory(gt, est, options).ate.rmse;
  EXPECT_GT(se3, 3 * sim3);
}

}  // namespace
}  // namespace mspipe::eval

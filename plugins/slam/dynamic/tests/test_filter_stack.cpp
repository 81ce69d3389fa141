#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dynamic/epipolar_filter.hpp"
#include "dynamic/filter_catalog.hpp"
#include "dynamic/filter_stack.hpp"
#include "dynamic/reprojection_filter.hpp"
#include "dynamic/robust_pose.hpp"
#include "dynamic/semantic_filter.hpp"
#include "mspipe/error.hpp"
#include "mspipe/runtime/registry.hpp"
#include "synthetic_filter_input.hpp"

namespace mspipe::slam {
namespace {

FilterStackOptions stack_options(std::vector<std::string> filters, const std::string& combination) {
  FilterStackOptions o;
  o.filters = std::move(filters);
  o.combination = combination;
  return o;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

int count(const std::vector<std::uint8_t>& v) { return static_cast<int>(std::count(v.begin(), v.end(), 1)); }

TEST(FeatureFilterStack, UnionIsAnyFilterAndCountsEach) {
  FeatureFilterStack stack(stack_options({"epipolar,semantic"}, "union"));
  ASSERT_EQ(stack.names(), (std::vector<std::string>{"epipolar", "semantic"}));
  std::uint64_t totals[2] = {0, 0}, rejected = 0;
  for (const auto& pair : testing::shared_pairs(10)) {
    std::vector<std::uint8_t> dynamic;
    stack.classify(pair->input, dynamic);
    ASSERT_EQ(dynamic.size(), pair->input.keypoints.size());
    EXPECT_TRUE(pair->input.suspected_dynamic.empty());  // the caller's input is not changed
    std::vector<std::uint8_t> epi(dynamic.size(), 0), sem(dynamic.size(), 0);
    SemanticFilter(SemanticOptions{}).classify(pair->input, sem);
    // The semantic filter runs first: its features are the epipolar filter's suspicion.
    FeatureFilterInput suspected = pair->input;
    suspected.suspected_dynamic = sem;
    EpipolarFilter(EpipolarOptions{}).classify(suspected, epi);
    for (std::size_t i = 0; i < dynamic.size(); ++i) EXPECT_EQ(dynamic[i], epi[i] | sem[i]) << i;
    EXPECT_EQ(stack.counts()[0].frame, static_cast<std::uint64_t>(count(epi)));
    EXPECT_EQ(stack.counts()[1].frame, static_cast<std::uint64_t>(count(sem)));
    EXPECT_EQ(stack.last_rejected(), static_cast<std::uint64_t>(count(dynamic)));
    totals[0] += count(epi);
    totals[1] += count(sem);
    rejected += count(dynamic);
  }
  EXPECT_EQ(stack.frames(), 3u);
  EXPECT_EQ(stack.counts()[0].total, totals[0]);
  EXPECT_EQ(stack.counts()[1].total, totals[1]);
  EXPECT_EQ(stack.total_rejected(), rejected);
  EXPECT_GT(stack.counts()[1].tested, 0u);
}

// The tracker's overload (the input given up, the suspicion added in place)
// judges as the copying one; a suspicion the caller brings is kept and used
// by a stack without semantic filters.
TEST(FeatureFilterStack, GivenUpInputAndCallerSuspicion) {
  const auto& pair = *testing::shared_pairs(10)[1];
  std::vector<std::uint8_t> copied, given_up;
  FeatureFilterStack(stack_options({"epipolar,semantic"}, "union")).classify(pair.input, copied);
  FeatureFilterInput moved = pair.input;
  FeatureFilterStack(stack_options({"epipolar,semantic"}, "union")).classify(std::move(moved), given_up);
  EXPECT_EQ(given_up, copied);
  // Epipolar alone, the semantic verdict brought by the caller: as the filter on that input.
  std::vector<std::uint8_t> sem(pair.input.keypoints.size(), 0), alone, expected(sem.size(), 0);
  SemanticFilter(SemanticOptions{}).classify(pair.input, sem);
  ASSERT_GT(count(sem), 0);
  FeatureFilterInput with_suspicion = pair.input;
  with_suspicion.suspected_dynamic = sem;
  FeatureFilterStack(stack_options({"epipolar"}, "union")).classify(with_suspicion, alone);
  EpipolarFilter(EpipolarOptions{}).classify(with_suspicion, expected);
  EXPECT_EQ(alone, expected);
  std::vector<std::uint8_t> blind(sem.size(), 0);
  EpipolarFilter(EpipolarOptions{}).classify(pair.input, blind);
  EXPECT_NE(expected, blind) << "the suspicion changed nothing: the test cannot tell";
}

// A frame with three kinds of evidence: the moving instruments (semantic and
// geometric), tissue map points displaced by 2 cm (geometric only: a wrong
// match, say), and a static tissue region added to the mask (semantic only).
struct Evidence {
  Frame frame;
  FeatureFilterInput input;
  std::vector<std::size_t> displaced, fake_object;
  std::vector<std::size_t> instrument;  // truth-dynamic features with a map point
};

Evidence make_evidence(const testing::SyntheticPair& pair) {
  Evidence e;
  e.frame = pair.current.frame;
  e.frame.mask = e.frame.mask.clone();
  e.input = pair.input;
  e.input.frame = &e.frame;
  const cv::Mat& mask = pair.current.frame.mask;
  // A tissue square with at least 10 mapped static features becomes a semantic object.
  cv::Rect fake;
  for (int y = 20; y + 90 < mask.rows && fake.area() == 0; y += 30)
    for (int x = 20; x + 90 < mask.cols && fake.area() == 0; x += 30) {
      const cv::Rect r(x, y, 80, 80), wide(x - 10, y - 10, 100, 100);
      if (cv::countNonZero(mask(wide)) > 0) continue;
      int n = 0;
      for (std::size_t i = 0; i < e.input.keypoints.size(); ++i)
        n += r.contains(e.input.keypoints[i].pt) && pair.truth[i] == testing::kStatic && e.input.has_map_point[i];
      if (n >= 10) fake = r;
    }
  EXPECT_GT(fake.area(), 0) << "no tissue square for the fake object";
  e.frame.mask(fake).setTo(255);
  for (std::size_t i = 0; i < e.input.keypoints.size(); ++i) {
    if (fake.contains(e.input.keypoints[i].pt)) {
      e.fake_object.push_back(i);
      continue;
    }
    if (pair.truth[i] == testing::kDynamic && e.input.has_map_point[i]) e.instrument.push_back(i);
    if (pair.truth[i] == testing::kStatic && e.input.has_map_point[i] && i % 25 == 0 && e.displaced.size() < 20) {
      e.input.map_point_world[i] += Eigen::Vector3d(0.02, 0.0, 0.0);
      e.displaced.push_back(i);
    }
  }
  return e;
}

int rejected(const std::vector<std::uint8_t>& dynamic, const std::vector<std::size_t>& which) {
  int n = 0;
  for (std::size_t i : which) n += dynamic[i];
  return n;
}

TEST(FeatureFilterStack, CombinationsReasonPerObject) {
  const auto& pair = *testing::shared_pairs(10)[1];
  const Evidence e = make_evidence(pair);
  ASSERT_GE(e.fake_object.size(), 10u);
  ASSERT_EQ(e.displaced.size(), 20u);
  ASSERT_GT(e.instrument.size(), 20u);
  std::vector<std::uint8_t> u, inter, prior;
  FeatureFilterStack(stack_options({"semantic", "reprojection"}, "union")).classify(e.input, u);
  FeatureFilterStack(stack_options({"semantic", "reprojection"}, "intersection")).classify(e.input, inter);
  FeatureFilterStack(stack_options({"semantic", "reprojection"}, "prior")).classify(e.input, prior);
  const int n_inst = static_cast<int>(e.instrument.size()), n_fake = static_cast<int>(e.fake_object.size());
  // Union (Bescos): everything any filter flags.
  EXPECT_EQ(rejected(u, e.instrument), n_inst);
  EXPECT_EQ(rejected(u, e.fake_object), n_fake);
  EXPECT_EQ(rejected(u, e.displaced), 20);
  // Intersection (DS-SLAM): the moving objects only, all of their features.
  EXPECT_EQ(rejected(inter, e.instrument), n_inst);
  EXPECT_EQ(rejected(inter, e.fake_object), 0);
  EXPECT_EQ(rejected(inter, e.displaced), 0);
  // Semantic prior refined by geometry: objects unless shown static, plus geometric outliers.
  EXPECT_EQ(rejected(prior, e.instrument), n_inst);
  EXPECT_EQ(rejected(prior, e.fake_object), 0);
  EXPECT_EQ(rejected(prior, e.displaced), 20);
  // Every instrument feature goes with its object in the per-object modes, tested or not.
  for (std::size_t i = 0; i < pair.truth.size(); ++i)
    if (pair.truth[i] == testing::kDynamic) {
      EXPECT_EQ(inter[i], 1) << i;
      EXPECT_EQ(prior[i], 1) << i;
    }
}

// Without geometric evidence (no map points: a tracker that lost the map),
// the prior keeps every object dynamic and the intersection keeps none.
TEST(FeatureFilterStack, ObjectsWithoutGeometricEvidence) {
  const auto& pair = *testing::shared_pairs(10)[0];
  FeatureFilterInput in = pair.input;
  std::fill(in.has_map_point.begin(), in.has_map_point.end(), false);
  std::vector<std::uint8_t> inter, prior, sem(in.keypoints.size(), 0);
  FeatureFilterStack(stack_options({"semantic", "reprojection"}, "intersection")).classify(in, inter);
  FeatureFilterStack(stack_options({"semantic", "reprojection"}, "prior")).classify(in, prior);
  SemanticFilter(SemanticOptions{}).classify(in, sem);
  EXPECT_EQ(count(inter), 0);
  EXPECT_EQ(prior, sem);
}

// Issue 23: filters must never take the tracker below what it needs. A
// verdict that would leave the pose too few map points falls back to the
// semantic one, and when that too is short, to none; the frames are counted.
TEST(FeatureFilterStack, AVerdictRemovingThePosesSupportIsDegradedNotApplied) {
  const auto& pair = *testing::shared_pairs(10)[1];
  const std::size_t n = pair.input.keypoints.size();
  // Semantic alone takes every map point: a mask over the whole view (a network gone wrong).
  Frame covered = pair.current.frame;
  covered.mask = cv::Mat(covered.mask.size(), CV_8UC1, cv::Scalar(255));
  FeatureFilterInput all_masked = pair.input;
  all_masked.frame = &covered;
  std::vector<std::uint8_t> raw(n, 0), guarded;
  SemanticFilter(SemanticOptions{}).classify(all_masked, raw);
  ASSERT_GT(count(raw), static_cast<int>(0.9 * static_cast<double>(n)));
  FeatureFilterStack alone(stack_options({"semantic"}, "union"));
  alone.classify(all_masked, guarded);
  EXPECT_EQ(count(guarded), 0);
  EXPECT_EQ(alone.last_degradation(), FeatureFilterStack::Degradation::kOverruled);
  EXPECT_EQ(alone.overruled_frames(), 1u);
  EXPECT_EQ(alone.kept_by_degradation(), static_cast<std::uint64_t>(count(raw)));
  EXPECT_EQ(alone.last_rejected(), 0u);

  // Geometry takes most tissue map points (each displaced by 2 cm in its own
  // direction: a motion estimate gone wrong), the network's masks are sane:
  // the semantic verdict stays.
  FeatureFilterInput displaced = pair.input;
  int moved = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (pair.truth[i] == testing::kStatic && displaced.has_map_point[i] && i % 10 != 0) {
      const double a = 2.399963 * static_cast<double>(i);  // golden-angle directions
      displaced.map_point_world[i] += 0.02 * Eigen::Vector3d(std::cos(a), std::sin(a), 0.5 * std::cos(3 * a));
      ++moved;
    }
  std::vector<std::uint8_t> sem(n, 0), full;
  SemanticFilter(SemanticOptions{}).classify(displaced, sem);
  int mapped_left_by_semantic = 0;
  for (std::size_t i = 0; i < n; ++i) mapped_left_by_semantic += displaced.has_map_point[i] && !sem[i];
  FilterStackOptions unbounded = stack_options({"semantic", "reprojection"}, "union");
  unbounded.min_pose_support = 0;
  unbounded.max_rejected_fraction = 1.0;
  FeatureFilterStack(unbounded).classify(displaced, full);
  int mapped_left_by_full = 0;
  for (std::size_t i = 0; i < n; ++i) mapped_left_by_full += displaced.has_map_point[i] && !full[i];
  ASSERT_LT(mapped_left_by_full, mapped_left_by_semantic / 2) << "reprojection did not take most map points";
  FilterStackOptions o = stack_options({"semantic", "reprojection"}, "union");
  o.min_pose_support = mapped_left_by_semantic;  // what the semantic verdict leaves, and more than the full one
  std::vector<std::uint8_t> both;
  FeatureFilterStack stack(o);
  stack.classify(displaced, both);
  EXPECT_EQ(stack.last_degradation(), FeatureFilterStack::Degradation::kSemanticOnly);
  EXPECT_EQ(both, sem);
  EXPECT_EQ(stack.semantic_only_frames(), 1u);
  EXPECT_EQ(stack.kept_by_degradation(), static_cast<std::uint64_t>(count(full) - count(sem)));
  EXPECT_GT(stack.counts()[1].frame, static_cast<std::uint64_t>(moved) / 2);  // what reprojection said, still counted
}

// With a map, a verdict that rejects most features but leaves the pose its
// support stands (instruments may cover most of the view); without one
// (initialisation), the share is bounded.
TEST(FeatureFilterStack, TheShareBoundHoldsOnlyWithoutAMap) {
  const auto& pair = *testing::shared_pairs(10)[1];
  const std::size_t n = pair.input.keypoints.size();
  std::vector<std::uint8_t> sem(n, 0);
  SemanticFilter(SemanticOptions{}).classify(pair.input, sem);
  ASSERT_GT(count(sem), 10);
  FilterStackOptions o = stack_options({"semantic"}, "union");
  o.min_pose_support = 0;
  // A bound below what the verdict rejects.
  o.max_rejected_fraction = 0.5 * static_cast<double>(count(sem)) / static_cast<double>(n);
  std::vector<std::uint8_t> mapped;
  FeatureFilterStack with_map(o);
  with_map.classify(pair.input, mapped);
  EXPECT_EQ(mapped, sem);
  EXPECT_EQ(with_map.last_degradation(), FeatureFilterStack::Degradation::kNone);
  FeatureFilterInput no_map = pair.input;
  std::fill(no_map.has_map_point.begin(), no_map.has_map_point.end(), false);
  std::vector<std::uint8_t> initialising;
  FeatureFilterStack without_map(o);
  without_map.classify(no_map, initialising);
  EXPECT_EQ(count(initialising), 0);
  EXPECT_EQ(without_map.last_degradation(), FeatureFilterStack::Degradation::kOverruled);
}

TEST(FeatureFilterStack, AVerdictLeavingThePoseTooFewPointsIsDegraded) {
  const auto& pair = *testing::shared_pairs(10)[1];
  const std::size_t n = pair.input.keypoints.size();
  std::vector<std::uint8_t> sem(n, 0);
  SemanticFilter(SemanticOptions{}).classify(pair.input, sem);
  int mapped = 0, mapped_rejected = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mapped += pair.input.has_map_point[i];
    mapped_rejected += pair.input.has_map_point[i] && sem[i];
  }
  ASSERT_GT(mapped_rejected, 0);
  FilterStackOptions o = stack_options({"semantic"}, "union");
  o.max_rejected_fraction = 1.0;
  // Exactly what the verdict leaves: kept.
  o.min_pose_support = mapped - mapped_rejected;
  std::vector<std::uint8_t> kept;
  FeatureFilterStack at_bound(o);
  at_bound.classify(pair.input, kept);
  EXPECT_EQ(kept, sem);
  EXPECT_EQ(at_bound.last_degradation(), FeatureFilterStack::Degradation::kNone);
  // One more needed: overruled.
  o.min_pose_support = mapped - mapped_rejected + 1;
  std::vector<std::uint8_t> over;
  FeatureFilterStack above(o);
  above.classify(pair.input, over);
  EXPECT_EQ(count(over), 0);
  EXPECT_EQ(above.last_degradation(), FeatureFilterStack::Degradation::kOverruled);
  // A frame that never had that support (few map points) is not held to it.
  FeatureFilterInput few = pair.input;
  std::fill(few.has_map_point.begin(), few.has_map_point.end(), false);
  std::vector<std::uint8_t> unmapped;
  FeatureFilterStack(o).classify(few, unmapped);
  EXPECT_EQ(unmapped, sem);
}

TEST(FeatureFilterStack, ConfigurationErrorsNameTheProblem) {
  EXPECT_TRUE(FeatureFilterStack(stack_options({"none"}, "union")).empty());
  const std::string no_semantic = error_of([] { FeatureFilterStack(stack_options({"epipolar"}, "intersection")); });
  EXPECT_NE(no_semantic.find("filter_combination 'intersection' needs exactly one semantic filter"), std::string::npos)
      << no_semantic;
  EXPECT_NE(no_semantic.find("semantic: none; geometric: epipolar"), std::string::npos) << no_semantic;
  EXPECT_THROW(FeatureFilterStack(stack_options({"semantic"}, "prior")), ConfigError);
  EXPECT_NE(error_of([] { FeatureFilterStack(stack_options({"epipolr"}, "union")); }).find("did you mean 'epipolar'"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              FeatureFilterStack(stack_options({}, "majority"));
            }).find("combination = 'majority' is not one of: union, intersection, prior"),
            std::string::npos);
  FilterStackOptions bad = stack_options({"epipolar"}, "union");
  bad.filter_params = {"epipolar.threshold_px=-1"};
  EXPECT_NE(error_of([&] { FeatureFilterStack{bad}; }).find("'threshold_px' = -1 must be greater than 0"),
            std::string::npos);
  // Bounds the schema cannot express reach the filter's options check.
  bad.filter_params = {"reprojection.refine_threshold_px=5"};
  bad.filters = {"reprojection"};
  EXPECT_NE(error_of([&] {
              FeatureFilterStack{bad};
            }).find("feature filter 'reprojection': reprojection filter: refine_threshold_px = 5"),
            std::string::npos);
}

TEST(FeatureFilterStack, StageParametersRoundTrip) {
  const std::vector<ParamSpec> specs = FilterStackOptions::param_specs();
  Params p(specs);
  EXPECT_TRUE(validate_params(specs, p).empty());
  p.set("filters", std::vector<std::string>{"semantic", "epipolar"});
  p.set("filter_params", std::vector<std::string>{"semantic.dilation_px=4"});
  p.set("filter_combination", std::string("prior"));
  p.set("filter_object_fraction", 0.6);
  EXPECT_TRUE(validate_params(specs, p).empty());
  const FilterStackOptions o = FilterStackOptions::from_params(p);
  EXPECT_EQ(o.filters, (std::vector<std::string>{"semantic", "epipolar"}));
  EXPECT_EQ(o.combination, "prior");
  EXPECT_DOUBLE_EQ(o.object_fraction, 0.6);
  EXPECT_EQ(o.min_object_tested, 5);
  EXPECT_DOUBLE_EQ(o.max_rejected_fraction, FilterStackOptions{}.max_rejected_fraction);
  EXPECT_EQ(o.min_pose_support, FilterStackOptions{}.min_pose_support);
  const FeatureFilterStack stack(o);
  EXPECT_EQ(stack.combination(), FilterCombination::kPrior);
  p.set("filter_combination", std::string("vote"));
  EXPECT_FALSE(validate_params(specs, p).empty());
  FilterStackOptions bad;
  bad.max_rejected_fraction = 0;
  EXPECT_EQ(bad.validate(), "max_rejected_fraction = 0 is outside (0, 1]");
  bad = FilterStackOptions{};
  bad.min_pose_support = -1;
  EXPECT_EQ(bad.validate(), "min_pose_support = -1 is below the minimum 0");
}

class UnsaidInputs : public SemanticFilter {
 public:
  explicit UnsaidInputs(const Params&) : SemanticFilter(SemanticOptions{}) {}
  static FeatureFilterInfo info() {
    return {"test_reads_unsaid", "a third-party filter that does not declare its inputs"};
  }
};

// The SLAM matches each frame to the previous one only for filters that read
// it; a filter that does not say is assumed to. The robust pose two filters
// share is computed once per frame and never reused for another frame.
TEST(FeatureFilterStack, SaysWhetherItReadsThePreviousFrameAndSharesThePose) {
  EXPECT_FALSE(FeatureFilterStack(stack_options({"semantic,appearance,reprojection"}, "union")).reads_previous());
  EXPECT_TRUE(FeatureFilterStack(stack_options({"semantic,epipolar"}, "union")).reads_previous());
  EXPECT_FALSE(FeatureFilterStack(stack_options({}, "union")).reads_previous());
  Registry registry;  // the built-in filters and a third-party one that does not declare its inputs
  for (const ExtensionSpecFn fn : builtin_filter_extensions()) registry.add_extension(fn);
  registry.add_extension(&feature_filter_extension<UnsaidInputs>, "third_party.so");
  FilterStackOptions with_unsaid = stack_options({"semantic,test_reads_unsaid"}, "union");
  with_unsaid.catalog = &registry;
  EXPECT_TRUE(FeatureFilterStack(with_unsaid).reads_previous());

  const auto& pairs = testing::shared_pairs(10);
  ASSERT_GE(pairs.size(), 2u);
  RobustPoseOptions o;
  o.source = PoseSource::kPnp;
  const RobustPose a0 = robust_pose(pairs[0]->input, o), b = robust_pose(pairs[1]->input, o);
  const RobustPose a1 = robust_pose(pairs[0]->input, o);  // after another frame: recomputed, the same
  const RobustPose a2 = robust_pose(pairs[0]->input, o);  // straight after: the stored answer
  ASSERT_TRUE(a0.valid && b.valid);
  EXPECT_TRUE(a0.T_camera_world.isApprox(a1.T_camera_world, 1e-12));
  EXPECT_TRUE(a0.T_camera_world.isApprox(a2.T_camera_world, 1e-12));
  EXPECT_FALSE(a0.T_camera_world.isApprox(b.T_camera_world, 1e-6));
  // The world shifted by d: not the same input, so not the stored answer but
  // the shifted pose T_cw * Translation(-d).
  FeatureFilterInput shifted = pairs[0]->input;
  const Eigen::Vector3d d(0.01, -0.02, 0.005);
  for (Eigen::Vector3d& X : shifted.map_point_world) X += d;
  const RobustPose m = robust_pose(shifted, o);
  ASSERT_TRUE(m.valid);
  EXPECT_TRUE(m.T_camera_world.isApprox(a0.T_camera_world * Eigen::Translation3d(-d), 1e-6));
  o.iterations = 50;  // other options: recomputed
  EXPECT_TRUE(robust_pose(pairs[0]->input, o).valid);
}

}  // namespace
}  // namespace mspipe::slam

// The registration stages through the framework: the built plugins loaded as
// `mspipe run` loads them, pipelines parsed and run in-process, metrics and
// artifacts checked against known answers.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <variant>

#include "model_io.hpp"
#include "mspipe/runtime/pipeline.hpp"
#include "mspipe/runtime/registry.hpp"
#include "mspipe/runtime/runner.hpp"
#include "registration_metrics.hpp"
#include "scratch_dir.hpp"
#include "synthetic_surface.hpp"

namespace mspipe::registration {
namespace {

namespace fs = std::filesystem;
const fs::path kPlugins = MSPIPE_PLUGIN_DIR;
const fs::path kSource = MSPIPE_SOURCE_DIR;
const fs::path kData = MSPIPE_SHARED_DATA;

const Registry& plugins() {
  static Registry* r = [] {
    auto* reg = new Registry;
    reg->load_file(kPlugins / "mspipe_registration.so");
    reg->load_file(kPlugins / "mspipe_sensors.so");
    return reg;
  }();
  return *r;
}

fs::path temp_dir(const std::string& name) { return mspipe::testing::scratch_dir("reg-" + name); }

struct PipelineRun {
  RunResult result;
  std::string log;
  fs::path out;
  double metric(const std::string& key) const {
    for (const auto& [k, v] : result.metrics)
      if (k == key && std::holds_alternative<double>(v)) return std::get<double>(v);
    return std::nan("");
  }
};

PipelineRun run(const Pipeline& p, const Diagnostics& diags, const std::string& name) {
  PipelineRun r;
  std::string errors;
  for (const auto& d : diags.sorted()) errors += format_diagnostic(d) + "\n";
  EXPECT_FALSE(diags.has_errors()) << errors;
  RunOptions o;
  o.sequential = true;
  r.out = temp_dir(name);
  o.out_dir = r.out;
  std::ostringstream log;
  o.log = &log;
  r.result = run_pipeline(p, plugins(), o);
  r.log = log.str();
  return r;
}

PipelineRun run_file(const fs::path& file, const std::map<std::string, std::string>& set, const std::string& name) {
  PipelineOverrides overrides;
  overrides.set = set;
  Diagnostics diags;
  const Pipeline p = load_pipeline(file, overrides, plugins(), diags);
  return run(p, diags, name);
}

PipelineRun run_text(const std::string& yaml, const fs::path& folder, const std::string& name) {
  Diagnostics diags;
  const Pipeline p = parse_pipeline(yaml, folder / "test.yaml", {}, plugins(), diags);
  return run(p, diags, name);
}

TEST(Stages, RegisterSyntheticPipelineRecoversTheCameraPose) {
  const PipelineRun r = run_file(kSource / "pipelines/register_synthetic.yaml", {}, "synthetic");
  ASSERT_EQ(r.result.status, RunResult::Status::kOk) << r.result.message << "\n" << r.log;
  EXPECT_EQ(r.metric("coarse.converged"), 1.0) << r.log;
  EXPECT_EQ(r.metric("fine.converged"), 1.0) << r.log;
  EXPECT_LT(r.metric("accuracy.tre_rmse_mm"), 1.0);
  EXPECT_LT(r.metric("accuracy.rot_err_deg"), 0.5);
  EXPECT_LT(r.metric("accuracy.trans_err_mm"), 1.0);
  EXPECT_GT(r.metric("fine.fitness"), 0.9);
  EXPECT_GT(r.metric("view.points"), 10000);
  EXPECT_TRUE(fs::exists(r.out / "apply" / "transform.txt") || fs::exists(r.out / "transform.txt")) << r.out;
}

TEST(Stages, RegisterPreopOnTheBunnyScans) {
  if (!fs::exists(kData / "clouds/bun0.pcd")) GTEST_SKIP() << "missing " << kData / "clouds/bun0.pcd";
  const PipelineRun r = run_file(kSource / "pipelines/register_preop.yaml", {}, "bunny");
  ASSERT_EQ(r.result.status, RunResult::Status::kOk) << r.result.message << "\n" << r.log;
  EXPECT_EQ(r.metric("coarse.converged"), 1.0) << r.log;
  EXPECT_EQ(r.metric("fine.converged"), 1.0) << r.log;
  EXPECT_GT(r.metric("fine.fitness"), 0.9);
  EXPECT_LT(r.metric("fine.inlier_rmse_mm"), 5.0);
  EXPECT_EQ(r.log.find("Failed to find match for field"), std::string::npos) << r.log;
}

// A model file and a moved copy with a known transform, for the pipelines below.
struct Files {
  fs::path dir, model, target, truth, wrong;
  Eigen::Isometry3d T;
  Eigen::Vector3d camera;  // the view's camera in the target frame (normals face it)
};

Files write_files(const std::string& name) {
  Files f;
  f.dir = temp_dir(name + "-in");
  const TriangleMesh mesh = testing::HeightField(5, 40.0).mesh(1.0);
  f.model = f.dir / "model.ply";
  write_mesh_ply(f.model, mesh);
  std::mt19937 rng(9);
  f.T = testing::random_pose(rng, 70.0, 40.0);
  const testing::View view = testing::partial_view(testing::HeightField(5, 40.0), rng, 0.35, 0.8, 0.2, f.T, false);
  f.camera = view.camera_in_target;
  f.target = f.dir / "view.ply";
  write_cloud_ply(f.target, view.cloud);
  f.truth = f.dir / "truth.txt";
  std::ofstream(f.truth) << format_transform(f.T);
  Eigen::Isometry3d off = f.T;
  off.translation() += Eigen::Vector3d(24, 0, 32);  // 40 mm off
  f.wrong = f.dir / "wrong.txt";
  std::ofstream(f.wrong) << format_transform(off);
  return f;
}

std::string chain(const Files& f, const std::string& global_params, const std::string& eval_params) {
  std::ostringstream camera;
  camera << "[" << f.camera.x() << ", " << f.camera.y() << ", " << f.camera.z() << "]";
  return "mspipe: 1\nnodes:\n"
         "  model: {type: registration.load_model, params: {model: " +
         f.model.string() +
         "}}\n"
         "  target: {type: registration.load_model, params: {model: " +
         f.target.string() +
         ", frame: camera}}\n"
         "  model_pre: {type: registration.preprocess, params: {voxel_mm: 2, viewpoint_mm: [0, 0, 500]}}\n"
         "  target_pre: {type: registration.preprocess, params: {voxel_mm: 2, viewpoint_mm: " +
         camera.str() +
         "}}\n"
         "  coarse: {type: registration.global, params: {voxel_mm: 2" +
         global_params +
         "}}\n"
         "  fine: {type: registration.icp, params: {max_correspondence_mm: 4}}\n"
         "  apply: {type: registration.apply, params: {points: [1, 2, 3], point_names: [tip]}}\n"
         "  accuracy: {type: eval.registration, params: {" +
         eval_params +
         "}}\n"
         "edges:\n"
         "  - model.cloud -> model_pre.cloud\n  - target.cloud -> target_pre.cloud\n"
         "  - model_pre.cloud -> coarse.source\n  - target_pre.cloud -> coarse.target\n"
         "  - model_pre.cloud -> fine.source\n  - target_pre.cloud -> fine.target\n"
         "  - coarse.transform -> fine.init\n  - fine.transform -> apply.transform\n"
         "  - model.mesh -> apply.mesh\n  - fine.transform -> accuracy.transform\n"
         "  - model.mesh -> accuracy.model\n";
}

TEST(Stages, ChainRecoversAKnownTransformAndAppliesIt) {
  const Files f = write_files("known");
  const PipelineRun r =
      run_text(chain(f, "", "groundtruth_file: " + f.truth.string() + ", fail_above: 1"), f.dir, "known");
  ASSERT_EQ(r.result.status, RunResult::Status::kOk) << r.result.message << "\n" << r.log;
  EXPECT_LT(r.metric("accuracy.tre_rmse_mm"), 0.5);
  EXPECT_LT(r.metric("accuracy.rot_err_deg"), 0.3);
  // The named point moved by the estimate equals the point moved by the truth.
  const Eigen::Vector3d tip = f.T * Eigen::Vector3d(1, 2, 3);
  EXPECT_NEAR(r.metric("apply.tip_x"), tip.x(), 0.3);
  EXPECT_NEAR(r.metric("apply.tip_y"), tip.y(), 0.3);
  EXPECT_NEAR(r.metric("apply.tip_z"), tip.z(), 0.3);
  // transform.txt holds the estimate, registered.ply the moved model with its labels.
  fs::path transform, ply;
  for (const auto& e : fs::recursive_directory_iterator(r.out)) {
    if (e.path().filename() == "transform.txt") transform = e.path();
    if (e.path().filename() == "registered.ply") ply = e.path();
  }
  ASSERT_FALSE(transform.empty()) << "no transform.txt under " << r.out;
  ASSERT_FALSE(ply.empty());
  EXPECT_LT(rotation_error_deg(read_transform_file(transform), f.T), 0.3);
  const TriangleMesh moved = load_model(ply);
  const TriangleMesh original = load_model(f.model);
  ASSERT_EQ(moved.vertices.size(), original.vertices.size());
  EXPECT_EQ(moved.labels, original.labels);
  EXPECT_LT((moved.vertices[100].cast<double>() - f.T * original.vertices[100].cast<double>()).norm(), 0.5);
}

TEST(Stages, EvalGatesOnTheErrorOfAGivenInitialGuess) {
  // init_file skips matching and ICP finds hardly a pair within 1 mm: the 40 mm offset shows in the errors and fails
  // the 1 mm gate (exit 3), without failing the run.
  const Files f = write_files("gate");
  std::string yaml =
      chain(f, ", init_file: " + f.wrong.string(), "groundtruth_file: " + f.truth.string() + ", fail_above: 1");
  yaml.replace(yaml.find("max_correspondence_mm: 4"), 24, "max_correspondence_mm: 1");
  const PipelineRun r = run_text(yaml, f.dir, "gate");
  EXPECT_EQ(r.result.status, RunResult::Status::kQualityGateFailed) << r.result.message << "\n" << r.log;
  EXPECT_GT(r.metric("accuracy.trans_err_mm"), 20.0);
  EXPECT_GT(r.metric("accuracy.tre_rmse_mm"), 20.0);
  EXPECT_EQ(r.metric("fine.converged"), 0.0);
  EXPECT_NE(r.log.find("did not converge"), std::string::npos) << r.log;
}

TEST(Stages, UnrelatedCloudsAreReportedNotConverged) {
  Files f = write_files("unrelated");
  // The target: uniform random points, nothing like the model.
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-30, 30);
  PointCloud noise;
  auto pts = std::make_shared<PointCloud::Cloud>();
  for (int i = 0; i < 3000; ++i) pts->push_back(testing::make_point(Eigen::Vector3d(u(rng), u(rng), u(rng))));
  noise.points = pts;
  noise.unit = "mm";
  write_cloud_ply(f.target, noise);
  const PipelineRun r = run_text(chain(f, ", require_convergence: true", "min_fitness: 0"), f.dir, "unrelated");
  EXPECT_EQ(r.result.status, RunResult::Status::kQualityGateFailed) << r.result.message << "\n" << r.log;
  EXPECT_EQ(r.metric("coarse.converged"), 0.0);
  EXPECT_NE(r.log.find("not to be trusted"), std::string::npos) << r.log;
}

TEST(Stages, BadParametersAreRefusedWithTheirNames) {
  const Files f = write_files("bad");
  std::string yaml = chain(f, ", ransac_distance_factor: -1", "");
  Diagnostics diags;
  parse_pipeline(yaml, f.dir / "test.yaml", {}, plugins(), diags);
  ASSERT_TRUE(diags.has_errors());
  std::string text;
  for (const auto& d : diags.sorted()) text += format_diagnostic(d);
  EXPECT_NE(text.find("ransac_distance_factor"), std::string::npos) << text;
  // A combination only configure() can check: 2 names for 3 numbers.
  yaml = chain(f, "", "");
  yaml.replace(yaml.find("point_names: [tip]"), 18, "point_names: [tip, base]");
  const PipelineRun r = run_text(yaml, f.dir, "bad");
  EXPECT_EQ(r.result.status, RunResult::Status::kConfigError);
  EXPECT_NE(r.result.message.find("point_names"), std::string::npos) << r.result.message;
}

}  // namespace
}  // namespace mspipe::registration

// Stage adapters over model_io.hpp, visible_surface.hpp, poisson_smoothing.hpp
// and depth_cloud.hpp: registration.load_model, registration.visible_surface,
// registration.depth_to_cloud and registration.apply.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "cloud_checks.hpp"
#include "depth_cloud.hpp"
#include "model_io.hpp"
#include "mspipe/artifact.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/mesh.hpp"
#include "mspipe/payloads/point_cloud.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/payloads/transform.hpp"
#include "mspipe/plugin.hpp"
#include "poisson_smoothing.hpp"
#include "visible_surface.hpp"

namespace mspipe::registration {
namespace {

class LoadModelStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("registration.load_model",
                     "Loads a mesh or cloud (PLY, PCD, OBJ, STL, VTK) or a folder of structures")
        .description(
            "A folder loads one file per structure (sorted by name) as labels 1..N named after the files, "
            "coloured by a colours.txt when present. Coordinates are converted from 'unit' to 'output_unit'. "
            "Emits the model once (mesh and its vertices as a cloud), then ends its stream.")
        .output<TriangleMesh>("mesh", "the model (no triangles for a cloud file), in output_unit")
        .output<PointCloud>("cloud", "the model's vertices with normals and labels, in output_unit")
        .param(ParamSpec::path("model").help("file or folder"))
        .param(ParamSpec::text("unit", "mm").one_of({"mm", "m"}).help("unit of the coordinates in the file"))
        .param(ParamSpec::text("output_unit", "mm").one_of({"mm", "m"}).help("unit of the emitted model"))
        .param(ParamSpec::text("frame", "model").help("frame name of the emitted model"));
  }
  void configure(const Params& p) override {
    path_ = p.path("model");
    options_.file_unit = p.text("unit");
    options_.output_unit = p.text("output_unit");
    options_.frame = p.text("frame");
    if (path_.empty()) throw ConfigError("'model' is empty");
  }
  Flow process(const Inputs&, Outputs& out) override {
    auto mesh = std::make_shared<TriangleMesh>(load_model(path_, options_));
    context().metric("vertices", static_cast<double>(mesh->vertices.size()));
    context().metric("triangles", static_cast<double>(mesh->triangles.size()));
    context().metric("structures", mesh->label_names.empty() ? 1.0 : double(mesh->label_names.size() - 1));
    // NaN vertices are kept (triangles index them) but the preprocessing drops them: say how many.
    const auto nonfinite = std::count_if(mesh->vertices.begin(), mesh->vertices.end(),
                                         [](const Eigen::Vector3f& v) { return !v.allFinite(); });
    context().metric("nonfinite_vertices", static_cast<double>(nonfinite));
    if (nonfinite > 0)
      context().warn(path_ + ": " + std::to_string(nonfinite) + " of " + std::to_string(mesh->vertices.size()) +
                     " vertices are NaN or infinite (dropped by registration.preprocess)");
    const double extent = finite_extent(mesh->vertices) * unit_factor(options_.output_unit, options_.file_unit);
    const std::string note = implausible_extent_note(extent, options_.file_unit);
    if (!note.empty()) context().warn(path_ + ": " + note);
    out.emit("cloud", mesh_to_cloud(*mesh), 0.0);
    out.emit("mesh", std::shared_ptr<const TriangleMesh>(std::move(mesh)), 0.0);
    return Flow::kEndOfStream;
  }

 private:
  std::string path_;
  LoadModelOptions options_;
};

Eigen::Isometry3d pose_from_params(const Params& p, const std::string& file_param, const std::string& xyz_param,
                                   const std::string& rpy_param) {
  if (!p.path(file_param).empty()) return read_transform_file(p.path(file_param));
  const auto& t = p.reals(xyz_param);
  const auto& r = p.reals(rpy_param);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double d = M_PI / 180.0;
  T.linear() =
      (Eigen::AngleAxisd(r[2] * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(r[1] * d, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(r[0] * d, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  T.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return T;
}

class VisibleSurfaceStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("registration.visible_surface", "The part of a model visible from a camera pose (z-buffer)")
        .description(
            "Renders the model's triangles into a depth buffer of a pinhole camera (OpenCV axes) and keeps the "
            "vertices within depth_tolerance of it, and the triangles whose corners all survive. The camera pose "
            "T_model_camera comes from camera_pose_file (4x4) or position/rpy_deg, in the model's unit. With "
            "poisson_depth > 0 the visible part is first smoothed by Poisson surface reconstruction (thesis "
            "6.1.2: removes segmentation artefacts; octree depth poisson_depth, trimmed to within poisson_trim "
            "of the model, labels from the nearest model vertex) and its normals recomputed.")
        .input<TriangleMesh>("mesh", "model with triangles")
        .output<TriangleMesh>("mesh", "visible part")
        .output<PointCloud>("cloud", "visible vertices")
        .param(ParamSpec::path("camera_pose_file", "").help("4x4 T_model_camera; overrides position/rpy_deg"))
        .param(ParamSpec::reals("position", {0, 0, 0}).length(3, 3).help("camera position, model unit"))
        .param(ParamSpec::reals("rpy_deg", {0, 0, 0}).length(3, 3).unit("deg").help("camera roll, pitch, yaw"))
        .param(ParamSpec::reals("intrinsics", {500, 500, 320, 240}).length(4, 4).unit("px").help("fx fy cx cy"))
        .param(ParamSpec::integers("size", {640, 480}).length(2, 2).unit("px").help("width height"))
        .param(ParamSpec::real("depth_tolerance", 0.0).min(0).help("model unit; 0: 1% of the depth"))
        .param(ParamSpec::integer("poisson_depth", 0).range(0, 14).help("Poisson smoothing octree depth; 0: off"))
        .param(ParamSpec::real("poisson_point_weight", 4.0).min(0).help("screening weight of the vertices"))
        .param(ParamSpec::real("poisson_trim", 0.0).min(0).help("model unit; 0: 2 x the median edge length"));
  }
  void configure(const Params& p) override {
    camera_.T_model_camera = pose_from_params(p, "camera_pose_file", "position", "rpy_deg");
    const auto& k = p.reals("intrinsics");
    camera_.fx = k[0];
    camera_.fy = k[1];
    camera_.cx = k[2];
    camera_.cy = k[3];
    camera_.width = static_cast<int>(p.integers("size")[0]);
    camera_.height = static_cast<int>(p.integers("size")[1]);
    camera_.depth_tolerance = p.real("depth_tolerance");
    if (const auto problem = camera_.validate(); !problem.empty()) throw ConfigError(problem);
    poisson_depth_ = static_cast<int>(p.integer("poisson_depth"));
    poisson_.depth = std::max(2, poisson_depth_);
    poisson_.point_weight = p.real("poisson_point_weight");
    poisson_.trim_distance = p.real("poisson_trim");
    if (const auto problem = poisson_.validate(); !problem.empty()) throw ConfigError(problem);
  }
  Flow process(const Inputs& in, Outputs& out) override {
    auto mesh = in.get<TriangleMesh>("mesh");
    TriangleMesh seen = visible_surface(*mesh, camera_);
    if (poisson_depth_ > 0 && !seen.vertices.empty()) {
      const std::size_t before = seen.vertices.size();
      seen = poisson_smooth(seen, poisson_);
      context().metric("poisson_vertices", static_cast<double>(seen.vertices.size()));
      context().info("Poisson smoothing: " + std::to_string(before) + " -> " + std::to_string(seen.vertices.size()) +
                     " vertices");
    }
    context().metric("visible_fraction",
                     mesh->vertices.empty() ? 0.0 : double(seen.vertices.size()) / mesh->vertices.size());
    if (seen.vertices.empty()) context().warn("no vertex of the model is visible from the camera");
    out.emit("cloud", mesh_to_cloud(seen), in.timestamp("mesh"));
    out.emit("mesh", std::move(seen), in.timestamp("mesh"));
    return Flow::kContinue;
  }

 private:
  VisibilityCamera camera_;
  PoissonOptions poisson_;
  int poisson_depth_ = 0;
};

class DepthToCloudStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("registration.depth_to_cloud", "A depth frame as a labelled cloud in its camera's frame")
        .description(
            "Back-projects the valid depth pixels (metres, pinhole camera, no distortion) of the selected frames, "
            "every stride-th pixel, skipping masked pixels (instruments) with use_mask; colours from the image, "
            "labels from the frame's labels. Adds Gaussian noise of noise_mm per coordinate (seeded per frame). "
            "With 'pose' connected (T_world_camera, e.g. the synthetic scene's ground truth, in pose_unit) it also "
            "emits T_camera_world in output_unit on 'groundtruth': the ground-truth T_target_model of a model "
            "given in world coordinates.")
        .input<Frame>("frame", "frames with depth")
        .input<CameraPose>("pose", "camera pose T_world_camera, zipped with the frames", kPortOptional)
        .output<PointCloud>("cloud", "points in the camera frame, output_unit")
        .output<Transform>("groundtruth", "T_camera_world (when 'pose' is connected)")
        .param(ParamSpec::integers("indices", {}).min(0).help("frame indices to convert; []: every frame"))
        .param(ParamSpec::integer("stride", 1).range(1, 64).unit("px"))
        .param(ParamSpec::real("noise_mm", 0.0).min(0).unit("mm").help("Gaussian noise per coordinate"))
        .param(ParamSpec::integer("seed", 1).min(0))
        .param(ParamSpec::real("min_depth_mm", 0.0).min(0).unit("mm"))
        .param(ParamSpec::real("max_depth_mm", 0.0).min(0).unit("mm").help("0: no limit"))
        .param(ParamSpec::flag("use_mask", true).help("skip masked pixels"))
        .param(ParamSpec::text("output_unit", "mm").one_of({"mm", "m"}))
        .param(ParamSpec::text("pose_unit", "m").one_of({"mm", "m"}).help("unit of the pose's translation"));
  }
  void configure(const Params& p) override {
    for (const auto i : p.integers("indices")) indices_.push_back(static_cast<std::uint64_t>(i));
    o_.stride = static_cast<int>(p.integer("stride"));
    o_.noise_std_m = p.real("noise_mm") * 1e-3;
    seed_ = static_cast<std::uint64_t>(p.integer("seed"));
    o_.min_depth_m = p.real("min_depth_mm") * 1e-3;
    o_.max_depth_m = p.real("max_depth_mm") * 1e-3;
    o_.use_mask = p.flag("use_mask");
    o_.output_unit = p.text("output_unit");
    pose_to_output_ = unit_factor(p.text("pose_unit"), o_.output_unit);
    if (const auto problem = o_.validate(); !problem.empty()) throw ConfigError(problem);
  }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto frame = in.get<Frame>("frame");
    if (!indices_.empty() && std::find(indices_.begin(), indices_.end(), frame->index) == indices_.end())
      return Flow::kContinue;
    DepthCloudOptions o = o_;
    o.seed = seed_ + frame->index;
    PointCloud cloud;
    try {
      cloud = depth_to_cloud(*frame, o);
    } catch (const std::invalid_argument& e) {
      throw DataError(frame->source.empty() ? "frame " + std::to_string(frame->index) : frame->source, e.what());
    }
    context().metric("points", static_cast<double>(cloud.points->size()));
    if (cloud.points->empty()) context().warn("frame " + std::to_string(frame->index) + " has no valid depth");
    const double ts = in.timestamp("frame");
    if (const auto pose = in.get<CameraPose>("pose")) {
      Transform gt;
      gt.T_to_from = pose->T_world_camera.inverse();
      gt.T_to_from.translation() *= pose_to_output_;
      gt.from_frame = "world";
      gt.to_frame = "camera";
      out.emit("groundtruth", std::move(gt), ts);
    }
    out.emit("cloud", std::move(cloud), ts);
    return Flow::kContinue;
  }

 private:
  std::vector<std::uint64_t> indices_;
  DepthCloudOptions o_;
  std::uint64_t seed_ = 1;
  double pose_to_output_ = 1000.0;
};

class ApplyStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("registration.apply", "Moves a model, its labels and named target points into another frame")
        .description(
            "Applies the transform to the mesh and/or cloud (labels and normals carried over) and to the named "
            "points (model unit, reported as <node>.<name>_x/_y/_z in the target frame). Writes the transform "
            "(4x4, transform_file) and the registered model (PLY, ply_file) as artifacts.")
        .input<Transform>("transform", "T_target_model")
        .input<TriangleMesh>("mesh", "model to move", kPortLatched | kPortOptional)
        .input<PointCloud>("cloud", "cloud to move", kPortLatched | kPortOptional)
        .output<TriangleMesh>("mesh", "moved model")
        .output<PointCloud>("cloud", "moved cloud")
        .param(ParamSpec::reals("points", {}).help("named points x y z ..., in the model's unit"))
        .param(ParamSpec::texts("point_names", {}).help("one name per point"))
        .param(ParamSpec::artifact("transform_file", "transform.txt").help("artifact: the 4x4 transform; empty: none"))
        .param(ParamSpec::artifact("ply_file", "registered.ply")
                   .help("artifact: the moved mesh (else cloud); empty: none"));
  }
  void configure(const Params& p) override {
    points_ = p.reals("points");
    names_ = p.texts("point_names");
    if (points_.size() % 3 != 0 || points_.size() / 3 != names_.size())
      throw ConfigError("'points' needs 3 numbers per name in 'point_names'");
    transform_file_ = p.text("transform_file");
    ply_file_ = p.text("ply_file");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    const auto T = in.get<Transform>("transform");
    const double ts = in.timestamp("transform");
    const Eigen::Isometry3f Tf(T->T_to_from.matrix().cast<float>());
    const float s = static_cast<float>(T->scale);
    std::shared_ptr<const TriangleMesh> moved_mesh;
    if (auto mesh = in.get<TriangleMesh>("mesh")) {
      auto m = std::make_shared<TriangleMesh>(*mesh);
      for (auto& v : m->vertices) v = s * (Tf.linear() * v) + Tf.translation();
      for (auto& n : m->normals) n = Tf.linear() * n;
      m->frame = T->to_frame.empty() ? m->frame : T->to_frame;
      moved_mesh = m;
      out.emit("mesh", moved_mesh, ts);
    }
    std::shared_ptr<const PointCloud> moved_cloud;
    if (auto cloud = in.get<PointCloud>("cloud")) {
      auto c = std::make_shared<PointCloud>(*cloud);
      auto pts = std::make_shared<PointCloud::Cloud>(*cloud->points);
      for (auto& p : pts->points) {
        p.getVector3fMap() = s * (Tf.linear() * p.getVector3fMap()) + Tf.translation();
        p.getNormalVector3fMap() = Tf.linear() * p.getNormalVector3fMap();
      }
      c->points = pts;
      c->frame = T->to_frame.empty() ? c->frame : T->to_frame;
      moved_cloud = c;
      out.emit("cloud", moved_cloud, ts);
    }
    for (std::size_t i = 0; i < names_.size(); ++i) {
      const Eigen::Vector3d p = T->apply(Eigen::Vector3d(points_[3 * i], points_[3 * i + 1], points_[3 * i + 2]));
      context().metric(names_[i] + "_x", p.x());
      context().metric(names_[i] + "_y", p.y());
      context().metric(names_[i] + "_z", p.z());
    }
    if (!transform_file_.empty())
      write_file_atomically(context().artifact_path(transform_file_), format_transform(T->T_to_from));
    if (!ply_file_.empty() && (moved_mesh || moved_cloud)) {
      AtomicPath file(context().artifact_path(ply_file_));
      try {
        if (moved_mesh)
          write_mesh_ply(file.temp_path(), *moved_mesh);
        else
          write_cloud_ply(file.temp_path(), *moved_cloud);
      } catch (const std::runtime_error& e) {  // named by its final name, not the hidden temporary one
        std::string why = e.what();
        why = why.substr(why.rfind(": ") == std::string::npos ? 0 : why.rfind(": ") + 2);
        throw Error("cannot write " + file.final_path().string() + ": " + why);
      }
      file.commit();
    }
    return Flow::kContinue;
  }

 private:
  std::vector<double> points_;
  std::vector<std::string> names_;
  std::string transform_file_, ply_file_;
};

}  // namespace
}  // namespace mspipe::registration

MSPIPE_STAGE(mspipe::registration::LoadModelStage)
MSPIPE_STAGE(mspipe::registration::VisibleSurfaceStage)
MSPIPE_STAGE(mspipe::registration::DepthToCloudStage)
MSPIPE_STAGE(mspipe::registration::ApplyStage)

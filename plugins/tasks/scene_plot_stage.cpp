// tasks.scene_plot: the executed task in one picture (scene_plot.hpp), written
// to the run folder when the streams end.
#include <opencv2/imgcodecs.hpp>

#include "mspipe/artifact.hpp"
#include "mspipe/payloads/mesh.hpp"
#include "mspipe/payloads/point_cloud.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "mspipe/payloads/task.hpp"
#include "mspipe/plugin.hpp"
#include "scene_plot.hpp"

namespace mspipe::tasks {
namespace {

double metres_per(const std::string& unit) { return unit == "mm" ? 1e-3 : 1.0; }

// Table 7.1's background is black, the map's colour: the cavity walls are drawn light grey instead.
const cv::Vec3b kBackground(205, 205, 205);

class ScenePlotStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("tasks.scene_plot", "Picture of the registered model, the map, the tool path and the target")
        .description(
            "Writes `file` (PNG) when the inputs end: a top view (x-y) above a side view (x-z) of the registered "
            "model (world; vertices in their Table 7.1 label colours), the SLAM map, the tool tip's path (the "
            "robot stream) and the estimated and true `target`, axes in mm, with a legend.")
        .input<TriangleMesh>("model", "the registered model, world (m or mm)", kPortLatched | kPortOptional)
        .input<PointCloud>("map", "the map, world (m or mm)", kPortLatched | kPortOptional)
        .input<RobotState>("robot", "the arm's states (e.g. tasks.closed_loop.robot)", kPortOptional)
        .input<TargetPoints>("targets", "the estimated targets", kPortLatched | kPortOptional)
        .input<TargetPoints>("groundtruth", "the true targets", kPortLatched | kPortOptional)
        .param(ParamSpec::artifact("file", "scene.png").help("artifact name"))
        .param(ParamSpec::text("target", "bladder_apex").help("the target point to mark"))
        .param(ParamSpec::text("title", "").help("above the panels; empty: the node's name"))
        .param(ParamSpec::integer("width", 1200).min(100).help("px"))
        .param(ParamSpec::integer("height", 1000).min(100).help("px"));
  }

  void configure(const Params& p) override {
    file_ = p.text("file");
    target_ = p.text("target");
    options_.title = p.text("title").empty() ? context().node_name() : p.text("title");
    options_.width = static_cast<int>(p.integer("width"));
    options_.height = static_cast<int>(p.integer("height"));
    if (auto problem = options_.validate(); !problem.empty()) throw ConfigError(problem);
    input_.target_name = target_;
  }

  Flow process(const Inputs& in, Outputs&) override {
    if (!latched_read_) {
      latched_read_ = true;
      if (auto m = in.get<TriangleMesh>("model")) add_model(*m);
      if (auto c = in.get<PointCloud>("map")) {
        const double k = metres_per(c->unit);
        for (const auto& q : c->points->points) input_.map.push_back(k * q.getVector3fMap().cast<double>());
      }
      input_.target_estimated = find_target(in.get<TargetPoints>("targets").get());
      input_.target_true = find_target(in.get<TargetPoints>("groundtruth").get());
    }
    if (auto r = in.get<RobotState>("robot")) input_.path.push_back(r->T_world_tool.translation());
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    const cv::Mat img = render_scene_plot(input_, options_);
    AtomicPath png(context().artifact_path(file_));
    if (!cv::imwrite(png.temp_path().string(), img)) throw Error("cannot write the scene plot " + file_);
    png.commit();
    context().metric("path_points", static_cast<double>(input_.path.size()));
  }

 private:
  std::optional<Eigen::Vector3d> find_target(const TargetPoints* t) const {
    if (!t) return std::nullopt;
    const TargetPoint* p = t->find(target_);
    if (!p || !p->valid) return std::nullopt;
    return p->position;
  }

  void add_model(const TriangleMesh& m) {
    const double k = metres_per(m.unit);
    const auto& table = surgical_labels();
    std::vector<bool> seen(table.size(), false);
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      input_.model.push_back(k * m.vertices[i].cast<double>());
      if (m.labels.empty()) continue;
      // A label id means its name when the mesh names its labels, else Table 7.1's id.
      int id = m.labels[i];
      if (id < static_cast<int>(m.label_names.size())) id = surgical_label_id(m.label_names[id]);
      if (id < 0 || id >= static_cast<int>(table.size())) {
        input_.model_colours.emplace_back(170, 170, 170);
        continue;
      }
      input_.model_colours.push_back(id == 0 ? kBackground : table[id].colour_bgr);
      seen[id] = true;
    }
    for (std::size_t id = 0; id < table.size(); ++id)
      if (seen[id])
        input_.model_legend.emplace_back(id == 0 ? "background (grey here)" : table[id].name,
                                         id == 0 ? kBackground : table[id].colour_bgr);
  }

  std::string file_, target_;
  ScenePlotOptions options_;
  ScenePlotInput input_;
  bool latched_read_ = false;
};

}  // namespace
}  // namespace mspipe::tasks

MSPIPE_STAGE(mspipe::tasks::ScenePlotStage)

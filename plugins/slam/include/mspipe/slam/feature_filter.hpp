// The dynamic-feature filter interface of slam.orb (the SLAM plugin's public
// header; header-only, so a filter's plugin links nothing of the SLAM). After
// a frame's features are extracted and matched (to the previous frame and to
// projected map points), and before any pose estimation or mapping uses them,
// the SLAM runs each configured filter; a filter marks features as dynamic and
// the tracker drops them. Filters live in any plugin: a plugin registers one
// with MSPIPE_FEATURE_FILTER, an extension of kind "feature_filter"
// (mspipe/extension.hpp), and a pipeline selects it by name in slam.orb's
// `filters` parameter, so new filters need no change to the SLAM.
//
// Writing a filter (in a source file of the plugin, beside MSPIPE_PLUGIN's):
//
//   class Blur : public mspipe::FeatureFilter {
//    public:
//     static mspipe::FeatureFilterInfo info() {
//       return {"blur", "features in blurred regions",
//               {mspipe::ParamSpec::real("min_sharpness", 10).min(0)}};
//     }
//     explicit Blur(const mspipe::Params& p) : min_(p.real("min_sharpness")) {}
//     void classify(const mspipe::FeatureFilterInput& in, std::vector<std::uint8_t>& dynamic) override;
//    private:
//     double min_;
//   };
//   MSPIPE_FEATURE_FILTER(Blur)
//
// The core registers it with the plugin's stages when the plugin is loaded:
// a name offered by two plugins is refused then, naming both files, and
// `mspipe plugins` and `mspipe inspect NAME` show it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "mspipe/extension.hpp"
#include "mspipe/params.hpp"
#include "mspipe/payloads/camera_model.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe {

/// A past view a filter may compare against (a covisible keyframe).
struct FeatureFilterReference {
  cv::Mat image;  ///< CV_8UC1 grey, as the SLAM saw it
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();
  double timestamp = 0.0;
};

/// What a filter sees for one frame. All pixel positions are undistorted,
/// level-0 pixels of the left/mono image; `camera` is the undistorted pinhole model.
struct FeatureFilterInput {
  const Frame* frame = nullptr;  ///< the incoming frame (mask, labels, depth)
  cv::Mat grey;                  ///< the image the features were extracted from (as captured: distorted)
  CameraModel camera;            ///< the undistorted pinhole model of the keypoints' positions
  /// The model of `grey` and `previous_grey` as captured, with their lens
  /// distortion (a filter that samples the images at its own positions maps
  /// them through it). Left invalid (default-constructed), `camera` is the
  /// images' model: no distortion.
  CameraModel image_camera;
  std::vector<cv::KeyPoint> keypoints;
  /// Per keypoint: its match in the previous frame, when there is one.
  std::vector<bool> has_previous;
  std::vector<Eigen::Vector2d> previous_pixel;
  cv::Mat previous_grey;  ///< empty for the first frame
  /// Per keypoint: the map point it was matched to, when there is one.
  std::vector<bool> has_map_point;
  std::vector<Eigen::Vector3d> map_point_world;
  std::vector<std::uint64_t> map_point_id;
  /// The pose predicted before optimisation (motion model), when available.
  bool has_predicted_pose = false;
  Eigen::Isometry3d T_camera_world_predicted = Eigen::Isometry3d::Identity();
  /// The previous frame's estimated pose, when it was tracked: with the
  /// prediction, the camera motion between the two images.
  bool has_previous_pose = false;
  Eigen::Isometry3d T_camera_world_previous = Eigen::Isometry3d::Identity();
  std::vector<FeatureFilterReference> references;  ///< covisible keyframes, best first
  /// Per keypoint, or empty for none: 1 when earlier evidence says it is
  /// probably dynamic (the SLAM's filter stack runs its semantic filters
  /// first and sets this from their verdicts). A geometric filter leaves these
  /// features out when it estimates the static scene's motion (F, H, a pose),
  /// where moving features are outliers that cost RANSAC iterations and can
  /// pull the estimate, and still judges them.
  std::vector<std::uint8_t> suspected_dynamic;
  bool suspected(std::size_t i) const { return i < suspected_dynamic.size() && suspected_dynamic[i] != 0; }

  /// Sizes every per-keypoint vector to keypoints.size() (no previous match,
  /// no map point), keeping what is already set. Call after filling keypoints.
  void resize_to_keypoints() {
    const std::size_t n = keypoints.size();
    has_previous.resize(n, false);
    previous_pixel.resize(n, Eigen::Vector2d::Zero());
    has_map_point.resize(n, false);
    map_point_world.resize(n, Eigen::Vector3d::Zero());
    map_point_id.resize(n, 0);
  }
  /// An empty string when the per-keypoint vectors match `keypoints` (an
  /// empty suspected_dynamic is none) and the
  /// camera is valid, else what is wrong (e.g. "has_previous has 3 entries for 5 keypoints").
  std::string check() const {
    const std::size_t n = keypoints.size();
    auto wrong = [n](const char* what, std::size_t size) {
      return std::string(what) + " has " + std::to_string(size) + " entries for " + std::to_string(n) + " keypoints";
    };
    if (has_previous.size() != n) return wrong("has_previous", has_previous.size());
    if (previous_pixel.size() != n) return wrong("previous_pixel", previous_pixel.size());
    if (has_map_point.size() != n) return wrong("has_map_point", has_map_point.size());
    if (map_point_world.size() != n) return wrong("map_point_world", map_point_world.size());
    if (map_point_id.size() != n) return wrong("map_point_id", map_point_id.size());
    if (!suspected_dynamic.empty() && suspected_dynamic.size() != n)
      return wrong("suspected_dynamic", suspected_dynamic.size());
    if (!camera.valid()) return "the camera model is not valid (size and focal lengths must be positive)";
    return {};
  }
};

/// A filter's detailed verdict, used by combinations that reason per object
/// (a feature's object comes from a semantic filter; geometric filters say
/// which features they could test at all).
struct FeatureFilterVerdict {
  std::vector<std::uint8_t> dynamic;  ///< per keypoint: 1 when judged dynamic
  /// Per keypoint: 1 when the filter had evidence about it (e.g. a previous
  /// match for the epipolar test); an untested feature is never dynamic.
  std::vector<std::uint8_t> tested;
  /// Per keypoint: the object (connected region) it lies on, -1 for none;
  /// empty when the filter does not segment objects.
  std::vector<int> object;
  int num_objects = 0;
  /// Set by the caller before evaluate(), kept by reset(): whether it
  /// combines the verdicts per object. When false a filter may leave
  /// `object` empty and skip segmenting (a union needs no objects).
  bool want_objects = true;
  /// Resets to n features, nothing dynamic, nothing tested, no objects.
  void reset(std::size_t n) {
    dynamic.assign(n, 0);
    tested.assign(n, 0);
    object.clear();
    num_objects = 0;
  }
};

class FeatureFilter {
 public:
  virtual ~FeatureFilter() = default;
  /// Sets dynamic[i] = 1 for each keypoint judged dynamic. `dynamic` has one
  /// entry per keypoint and may already hold other filters' verdicts: a
  /// filter only sets entries, combinations are the SLAM's job.
  virtual void classify(const FeatureFilterInput& input, std::vector<std::uint8_t>& dynamic) = 0;
  /// The detailed verdict. The default runs classify() on a cleared vector
  /// and marks every feature tested; filters that know better override it.
  virtual void evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) {
    verdict.reset(input.keypoints.size());
    classify(input, verdict.dynamic);
    verdict.tested.assign(input.keypoints.size(), 1);
  }
};

/// What a filter's evidence is, for combinations (semantic prior vs geometry).
enum class FeatureEvidence { kGeometric, kSemantic };

struct FeatureFilterInfo {
  FeatureFilterInfo() = default;
  FeatureFilterInfo(std::string name_, std::string summary_, std::vector<ParamSpec> params_ = {},
                    FeatureEvidence evidence_ = FeatureEvidence::kGeometric)
      : name(std::move(name_)), summary(std::move(summary_)), params(std::move(params_)), evidence(evidence_) {}

  std::string name;               ///< as written in `filters`, e.g. "epipolar"
  std::string summary;            ///< one line for `mspipe inspect`
  std::vector<ParamSpec> params;  ///< set in the pipeline as slam.orb's `filter_params` "name.param=value"
  /// Empty: MSPIPE_FEATURE_FILTER fills it with the class's constructor from Params.
  std::function<std::unique_ptr<FeatureFilter>(const Params&)> make;
  FeatureEvidence evidence = FeatureEvidence::kGeometric;
  /// Whether evaluate() reads the previous frame (has_previous,
  /// previous_pixel, previous_grey). When no configured filter does, the SLAM
  /// skips matching each frame to the previous one, which costs about as
  /// much as a cheap filter. Default true: safe for filters that do not say.
  bool reads_previous = true;
};

/// The extension kind of feature filters, and the version of this interface
/// (bumped when FeatureFilterInput, the verdict or FeatureFilterInfo change):
/// the SLAM refuses a filter built against another.
inline constexpr const char* kFeatureFilterKind = "feature_filter";
inline constexpr std::uint32_t kFeatureFilterInterfaceVersion = 2;

/// The extension declaration of filter class F (what MSPIPE_FEATURE_FILTER registers).
template <class F>
ExtensionSpec feature_filter_extension() {
  auto info = std::make_shared<FeatureFilterInfo>(F::info());
  if constexpr (std::is_constructible_v<F, const Params&>) {
    if (!info->make)
      info->make = [](const Params& p) -> std::unique_ptr<FeatureFilter> { return std::make_unique<F>(p); };
  }
  ExtensionSpec spec;
  spec.kind = kFeatureFilterKind;
  spec.name = info->name;
  spec.summary = info->summary;
  spec.params = info->params;
  spec.properties = {{"evidence", info->evidence == FeatureEvidence::kSemantic ? "semantic" : "geometric"},
                     {"reads the previous frame", info->reads_previous ? "yes" : "no"},
                     {"set in slam.orb as", "filters: {" + info->name +
                                                ": {PARAM: VALUE}}, or filter_params: " + info->name + ".PARAM=VALUE"}};
  spec.interface_version = kFeatureFilterInterfaceVersion;
  spec.details = std::move(info);
  return spec;
}

}  // namespace mspipe

/// Registers filter class CLASS with this plugin. CLASS has
/// `static mspipe::FeatureFilterInfo info()` and either a constructor from
/// `const mspipe::Params&` or an info().make.
#define MSPIPE_FEATURE_FILTER(CLASS) MSPIPE_EXTENSION(&::mspipe::feature_filter_extension<CLASS>)

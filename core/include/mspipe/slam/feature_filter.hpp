// The dynamic-feature filter hook of slam.orb. After a frame's features are
// extracted and matched (to the previous frame and to projected map points),
// and before any pose estimation or mapping uses them, the SLAM runs each
// configured filter; a filter marks features as dynamic and the tracker drops
// them. Filters live in any plugin: a plugin registers one with
// MSPIPE_FEATURE_FILTER and a pipeline selects it by name in slam.orb's
// `filters` parameter, so new filters need no change to the SLAM.
//
// Writing a filter (in any plugin source file):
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
// The registry lives in the core library, so a filter registered by one
// plugin is seen by the SLAM in another. Registration happens when the plugin
// is loaded and is undone when it is unloaded (the core's registry never
// unloads a plugin before exit; a library opened by hand may). A name
// registered by two libraries is an error naming both files, raised when the
// name is looked up.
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

#include "mspipe/export.hpp"
#include "mspipe/params.hpp"
#include "mspipe/payloads/camera_model.hpp"
#include "mspipe/payloads/frame.hpp"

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
  cv::Mat grey;                  ///< the image the features were extracted from
  CameraModel camera;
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
  MSPIPE_API void resize_to_keypoints();
  /// An empty string when the per-keypoint vectors match `keypoints` (an
  /// empty suspected_dynamic is none) and the
  /// camera is valid, else what is wrong (e.g. "has_previous has 3 entries for 5 keypoints").
  MSPIPE_API std::string check() const;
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
  MSPIPE_API void reset(std::size_t n);
};

class MSPIPE_API FeatureFilter {
 public:
  virtual ~FeatureFilter();
  /// Sets dynamic[i] = 1 for each keypoint judged dynamic. `dynamic` has one
  /// entry per keypoint and may already hold other filters' verdicts: a
  /// filter only sets entries, combinations are the SLAM's job.
  virtual void classify(const FeatureFilterInput& input, std::vector<std::uint8_t>& dynamic) = 0;
  /// The detailed verdict. The default runs classify() on a cleared vector
  /// and marks every feature tested; filters that know better override it.
  virtual void evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict);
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
  /// The file (shared object or executable) that registered it; filled by the registry.
  std::string origin;
};

/// Process-wide registry (lives in the core library, shared by all plugins).
/// Registers permanently. Throws PluginError when the name is taken (naming
/// both origins), empty or not made of [a-z0-9_], when a parameter name
/// contains '.' or '=', or when `make` is empty. `origin`, when empty, is the
/// file of the calling code.
MSPIPE_API void register_feature_filter(FeatureFilterInfo info);
/// The filter called `name`, or nullptr when none is. Throws PluginError when
/// two libraries registered that name (the message names both files).
MSPIPE_API const FeatureFilterInfo* find_feature_filter(const std::string& name);
/// Every registered name, sorted.
MSPIPE_API std::vector<std::string> feature_filter_names();
/// Problems found while plugins registered filters at load time (duplicate
/// names, invalid declarations), each naming the file; empty when none.
MSPIPE_API std::vector<std::string> feature_filter_problems();

/// Registration tied to an object's lifetime: registers on construction and
/// unregisters on destruction, so a filter disappears with the library that
/// defined it. Never throws (it runs while a library loads): a conflict or an
/// invalid declaration is recorded for find_feature_filter() and
/// feature_filter_problems(). The origin is the file holding this object.
class MSPIPE_API FeatureFilterRegistration {
 public:
  explicit FeatureFilterRegistration(FeatureFilterInfo info) noexcept;
  ~FeatureFilterRegistration();
  FeatureFilterRegistration(const FeatureFilterRegistration&) = delete;
  FeatureFilterRegistration& operator=(const FeatureFilterRegistration&) = delete;

 private:
  std::uint64_t id_ = 0;  // 0: nothing registered
};

// --- selecting and configuring filters -----------------------------------------

/// One filter chosen by a pipeline, with its parameters (defaults filled in).
struct FeatureFilterSelection {
  std::string name;
  Params params;
};

/// The filter names of a `filters` parameter: each element may itself be a
/// comma-separated list ("epipolar,semantic", as a `${filters}` argument
/// expands); blanks are trimmed; "none" (alone) or an empty list selects no
/// filter. Throws ConfigError for an unknown name (listing the registered
/// ones, with a suggestion), a repeated name or "none" mixed with others.
MSPIPE_API std::vector<std::string> parse_feature_filter_names(const std::vector<std::string>& filters);

/// Resolves `filters` (as above) and `filter_params` texts "name.param=value"
/// into each selected filter's Params, checked with validate_params. Values
/// are spelt as in a pipeline: true/false/on/off, numbers, text, lists as
/// "[1, 2]" or "1,2". A text for a registered filter that is not selected is
/// checked and ignored (so a pipeline can keep its tuning while `filters` is
/// switched). Throws ConfigError listing every problem, each naming the text:
/// no '=' or '.', unknown filter or parameter (with the valid names), a value
/// of the wrong type or out of bounds, a parameter set twice.
MSPIPE_API std::vector<FeatureFilterSelection> parse_feature_filter_params(
    const std::vector<std::string>& filters, const std::vector<std::string>& filter_params);

/// Makes the filter `name` with `params` (validated first: ConfigError naming
/// the filter and each problem). Throws ConfigError for an unknown name.
MSPIPE_API std::unique_ptr<FeatureFilter> make_feature_filter(const std::string& name, const Params& params);

namespace detail {
template <class F>
FeatureFilterInfo feature_filter_info() {
  FeatureFilterInfo info = F::info();
  if constexpr (std::is_constructible_v<F, const Params&>) {
    if (!info.make)
      info.make = [](const Params& p) -> std::unique_ptr<FeatureFilter> { return std::make_unique<F>(p); };
  }
  return info;
}
}  // namespace detail

}  // namespace mspipe

#define MSPIPE_FF_CAT_(a, b) a##b
#define MSPIPE_FF_CAT(a, b) MSPIPE_FF_CAT_(a, b)

/// Registers filter class CLASS while its library is loaded. CLASS has
/// `static mspipe::FeatureFilterInfo info()` and either a constructor from
/// `const mspipe::Params&` or an info().make. Use it in a source file of the
/// plugin itself: an object file in a static library that nothing references
/// is dropped by the linker, and its registration with it (there, register
/// from a function the plugin calls, holding FeatureFilterRegistration objects).
#define MSPIPE_FEATURE_FILTER(CLASS)                                                                                 \
  namespace {                                                                                                        \
  const ::mspipe::FeatureFilterRegistration MSPIPE_FF_CAT(mspipe_feature_filter_,                                    \
                                                          __LINE__){::mspipe::detail::feature_filter_info<CLASS>()}; \
  }

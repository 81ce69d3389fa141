// The dynamic-feature filters a tracker runs on each frame, chosen by
// configuration alone: which filters (any registered ones, by name), their
// parameters ("name.param=value" texts) and how their verdicts combine:
//
//  - union (Bescos et al., DynaSLAM): a feature is dynamic when any filter
//    says so;
//  - intersection (Yu et al., DS-SLAM): the semantic filter proposes objects
//    (connected regions of dynamic classes); an object is dynamic when at
//    least `object_fraction` of its geometrically tested features (and at
//    least `min_object_outliers` of them) are geometric outliers, and then
//    all its features go; geometric outliers off any object are kept;
//  - prior (semantic prior refined by geometry): every object of the semantic
//    prior is dynamic unless geometry shows it static (at least
//    `min_object_tested` tested features, fewer than `object_fraction` of them
//    outliers); geometric outliers off the objects are dynamic too.
// The per-object modes need exactly one semantic filter and at least one
// geometric one; the geometric outliers are the union of the geometric filters.
//
// Filters never take the tracker below what it needs (graceful degradation):
// when the combined verdict would leave fewer than `min_pose_support` features
// with a map point where there were at least that many (or, without a map to
// count them on: initialisation, tracking lost, would reject more than
// `max_rejected_fraction` of the features still available), the stack first
// falls back to the semantic verdict alone (a network's masks do not depend on
// a motion estimate that the moving features may have corrupted), and when
// that too is over the bound it rejects nothing in that frame. The degraded
// frames are counted, so a run says how often its filters were overruled.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mspipe/option_binder.hpp"
#include "mspipe/params.hpp"
#include "mspipe/slam/feature_filter.hpp"

namespace mspipe::slam {

enum class FilterCombination { kUnion, kIntersection, kPrior };

struct FilterStackOptions {
  std::vector<std::string> filters;        ///< names, as slam.orb's `filters` (comma lists, "none")
  std::vector<std::string> filter_params;  ///< "name.param=value"
  std::string combination = "union";       ///< union, intersection or prior
  double object_fraction = 0.5;            ///< (0, 1]
  int min_object_outliers = 3;             ///< intersection: >= 1
  int min_object_tested = 5;               ///< prior: >= 1
  /// Without a map (initialisation, tracking lost): largest share of the
  /// available features one frame's verdict may reject, in (0, 1]; 1: no bound.
  double max_rejected_fraction = 0.6;
  /// Features with a map point the verdict must leave (when there were at
  /// least this many), >= 0; 0 turns the bound off. 20: below it a pose is
  /// barely constrained; on tuning seeds 3-5 (crossing instruments) 30 and 40
  /// overruled correct verdicts (mean ATE 0.28-0.31 mm against 0.27 mm).
  int min_pose_support = 20;
  /// Where the filters are found: in a run, the registry of the loaded
  /// plugins (the stage's StageContext::extensions()); null: the SLAM's
  /// built-in filters alone. Not owned; it outlives the stack.
  const ExtensionCatalog* catalog = nullptr;
  /// Empty when valid, else a message naming the field, its value and the bound
  /// (the filter names and texts are checked when the stack is built).
  std::string validate() const;

  /// Binds the stage parameters that configure a stack to `o`'s members
  /// (option_binder.hpp): filters, filter_params, filter_combination,
  /// filter_object_fraction, filter_min_object_outliers,
  /// filter_min_object_tested, filter_max_rejected_fraction,
  /// filter_min_pose_support. Reading, `filters`' map-form settings
  /// (NAME.PARAM=VALUE) move to the front of filter_params.
  static void bind(OptionBinder& b, FilterStackOptions& o);
  /// The stage parameters that configure a stack, for a SLAM stage's spec():
  /// filters, filter_params, filter_combination, filter_object_fraction,
  /// filter_min_object_outliers, filter_min_object_tested,
  /// filter_max_rejected_fraction, filter_min_pose_support.
  static std::vector<ParamSpec> param_specs();
  /// The options from a stage's Params declared with param_specs().
  static FilterStackOptions from_params(const Params& params);
};

/// What one filter rejected.
struct FilterCount {
  std::string name;
  std::uint64_t frame = 0;   ///< in the last frame
  std::uint64_t total = 0;   ///< over every frame so far
  std::uint64_t tested = 0;  ///< features it could judge, over every frame
  double ms = 0.0;           ///< wall time in its evaluate(), over every frame
};

class FeatureFilterStack {
 public:
  /// Registers the built-in filters, then makes the selected ones. Throws
  /// ConfigError naming every problem (unknown filter or parameter, bad value,
  /// a per-object combination without one semantic and one geometric filter).
  explicit FeatureFilterStack(const FilterStackOptions& options);
  ~FeatureFilterStack();
  FeatureFilterStack(FeatureFilterStack&&) noexcept;
  FeatureFilterStack& operator=(FeatureFilterStack&&) noexcept;

  bool empty() const { return filters_.empty(); }
  /// Sets dynamic[i] = 1 for each feature the combination rejects (existing
  /// entries are kept); `dynamic` is resized to the keypoints when its size differs.
  /// The semantic filters run first; the geometric ones then see their
  /// dynamic features added to suspected_dynamic, so they estimate the static
  /// scene's motion without them (they still judge them, whatever the
  /// combination). This overload copies the input when it needs to add them.
  void classify(const FeatureFilterInput& input, std::vector<std::uint8_t>& dynamic);
  /// The same on an input the caller gives up: the suspicion is added in place.
  void classify(FeatureFilterInput&& input, std::vector<std::uint8_t>& dynamic);

  /// Per filter, in the configured order, what it rejected on its own.
  const std::vector<FilterCount>& counts() const { return counts_; }
  std::uint64_t last_rejected() const { return last_rejected_; }    ///< by the combination, last frame
  std::uint64_t total_rejected() const { return total_rejected_; }  ///< by the combination, every frame
  std::uint64_t frames() const { return frames_; }
  /// How the last frame's verdict was kept (see the header comment).
  enum class Degradation { kNone, kSemanticOnly, kOverruled };
  Degradation last_degradation() const { return last_degradation_; }
  /// Frames whose verdict fell back to the semantic one / was overruled.
  std::uint64_t semantic_only_frames() const { return semantic_only_frames_; }
  std::uint64_t overruled_frames() const { return overruled_frames_; }
  /// Features the full verdict would have rejected but the degraded one kept.
  std::uint64_t kept_by_degradation() const { return kept_by_degradation_; }
  const std::vector<std::string>& names() const { return names_; }
  /// Whether some filter reads the previous frame (FeatureFilterInfo::reads_previous).
  bool reads_previous() const { return reads_previous_; }
  FilterCombination combination() const { return combination_; }

 private:
  struct Item;
  std::vector<std::unique_ptr<Item>> filters_;
  std::vector<std::string> names_;
  std::vector<FilterCount> counts_;
  FilterCombination combination_ = FilterCombination::kUnion;
  FilterStackOptions options_;
  bool reads_previous_ = false;
  int semantic_ = -1;                   // index of the semantic filter in per-object modes
  std::vector<std::size_t> run_order_;  // indexes into filters_: semantic ones first
  bool adds_suspicion_ = false;         // semantic and geometric filters both present
  /// Runs the filters on `input`; `writable`, when not null, is `input` itself,
  /// given up by the caller, where the semantic verdicts are added as suspicion.
  void run(const FeatureFilterInput& input, FeatureFilterInput* writable, std::vector<std::uint8_t>& dynamic);
  std::uint64_t last_rejected_ = 0, total_rejected_ = 0, frames_ = 0;
  Degradation last_degradation_ = Degradation::kNone;
  std::uint64_t semantic_only_frames_ = 0, overruled_frames_ = 0, kept_by_degradation_ = 0;
  /// Applies the bounds to `out` (the combined verdict) in place.
  void degrade_if_needed(const FeatureFilterInput& input, const std::vector<std::uint8_t>& dynamic,
                         std::vector<std::uint8_t>& out);
};

}  // namespace mspipe::slam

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
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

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
  /// Empty when valid, else a message naming the field, its value and the bound
  /// (the filter names and texts are checked when the stack is built).
  std::string validate() const;

  /// The stage parameters that configure a stack, for a SLAM stage's spec():
  /// filters, filter_params, filter_combination, filter_object_fraction,
  /// filter_min_object_outliers, filter_min_object_tested.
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
  int semantic_ = -1;  // index of the semantic filter in per-object modes
  std::vector<std::size_t> run_order_;  // indexes into filters_: semantic ones first
  bool adds_suspicion_ = false;         // semantic and geometric filters both present
  /// Runs the filters on `input`; `writable`, when not null, is `input` itself,
  /// given up by the caller, where the semantic verdicts are added as suspicion.
  void run(const FeatureFilterInput& input, FeatureFilterInput* writable, std::vector<std::uint8_t>& dynamic);
  std::uint64_t last_rejected_ = 0, total_rejected_ = 0, frames_ = 0;
};

}  // namespace mspipe::slam

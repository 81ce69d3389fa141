#include "dynamic/filter_stack.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "dynamic/filter_catalog.hpp"
#include "dynamic/verdict_filter.hpp"
#include "mspipe/error.hpp"

namespace mspipe::slam {

std::string FilterStackOptions::validate() const {
  if (combination != "union" && combination != "intersection" && combination != "prior")
    return "combination = '" + combination + "' is not one of: union, intersection, prior";
  if (!(object_fraction > 0 && object_fraction <= 1))
    return "object_fraction = " + format_option(object_fraction) + " is outside (0, 1]";
  if (min_object_outliers < 1)
    return "min_object_outliers = " + std::to_string(min_object_outliers) + " is below the minimum 1";
  if (min_object_tested < 1)
    return "min_object_tested = " + std::to_string(min_object_tested) + " is below the minimum 1";
  if (!(max_rejected_fraction > 0 && max_rejected_fraction <= 1))
    return "max_rejected_fraction = " + format_option(max_rejected_fraction) + " is outside (0, 1]";
  if (min_pose_support < 0) return "min_pose_support = " + std::to_string(min_pose_support) + " is below the minimum 0";
  return {};
}

void FilterStackOptions::bind(OptionBinder& b, FilterStackOptions& o) {
  b.texts("filters", o.filters)
      .selects_extensions(kFeatureFilterKind)
      .help(
          "dynamic-feature filters, run before pose estimation: epipolar, reprojection, appearance, semantic, "
          "flow or any a plugin registers. A list of names (elements may be comma lists; none or empty: no "
          "filtering) or a map with each filter's parameters, e.g. {epipolar: {threshold_px: 1.5}, "
          "semantic: {}}; checked by mspipe validate");
  b.texts("filter_params", o.filter_params)
      .sets_extensions(kFeatureFilterKind)
      .help("more filter parameters as FILTER.PARAM=VALUE, e.g. epipolar.threshold_px=1.5");
  if (b.is_reading()) {
    // `filters` holds the names, then the settings of its map form (NAME.PARAM=VALUE), which go first.
    std::vector<std::string> names, settings;
    for (const std::string& element : o.filters)
      (element.find('=') != std::string::npos ? settings : names).push_back(element);
    settings.insert(settings.end(), o.filter_params.begin(), o.filter_params.end());
    o.filters = std::move(names);
    o.filter_params = std::move(settings);
  }
  b.text("filter_combination", o.combination)
      .one_of({"union", "intersection", "prior"})
      .help(
          "union: any filter (DynaSLAM); intersection: semantic objects confirmed by geometry (DS-SLAM); "
          "prior: semantic objects unless geometry shows them static, plus geometric outliers");
  b.real("filter_object_fraction", o.object_fraction)
      .greater_than(0)
      .max(1)
      .help("fraction of an object's tested features that must be geometric outliers for it to be moving");
  b.integer("filter_min_object_outliers", o.min_object_outliers)
      .min(1)
      .help("intersection: geometric outliers an object needs to be moving");
  b.integer("filter_min_object_tested", o.min_object_tested)
      .min(1)
      .help("prior: tested features an object needs before geometry may clear it");
  b.real("filter_max_rejected_fraction", o.max_rejected_fraction)
      .greater_than(0)
      .max(1)
      .help(
          "without a map (initialisation, tracking lost): largest share of a frame's features the filters "
          "may reject; above it the semantic verdict alone, then none, is kept (counted in "
          ".filter_degraded_frames); 1: no bound");
  b.integer("filter_min_pose_support", o.min_pose_support)
      .min(0)
      .help("features with a map point the filters must leave for the pose; else degraded as above; 0: no bound");
}

std::vector<ParamSpec> FilterStackOptions::param_specs() {
  std::vector<ParamSpec> specs;
  OptionBinder b = OptionBinder::declaring(specs);
  FilterStackOptions defaults;
  bind(b, defaults);
  return specs;
}

FilterStackOptions FilterStackOptions::from_params(const Params& p) {
  FilterStackOptions o;
  OptionBinder b = OptionBinder::reading(p);
  bind(b, o);
  return o;
}

struct FeatureFilterStack::Item {
  std::unique_ptr<FeatureFilter> filter;
  bool semantic = false;
  FeatureFilterVerdict verdict;
};

FeatureFilterStack::~FeatureFilterStack() = default;
FeatureFilterStack::FeatureFilterStack(FeatureFilterStack&&) noexcept = default;
FeatureFilterStack& FeatureFilterStack::operator=(FeatureFilterStack&&) noexcept = default;

FeatureFilterStack::FeatureFilterStack(const FilterStackOptions& options) : options_(options) {
  if (std::string e = options.validate(); !e.empty()) throw ConfigError("dynamic-feature filters: " + e);
  combination_ = options.combination == "intersection" ? FilterCombination::kIntersection
                 : options.combination == "prior"      ? FilterCombination::kPrior
                                                       : FilterCombination::kUnion;
  const ExtensionCatalog& catalog = options.catalog ? *options.catalog : builtin_filter_catalog();
  std::vector<std::string> semantic, geometric;
  for (ExtensionSelection& s : parse_feature_filter_params(options.filters, options.filter_params, catalog)) {
    auto item = std::make_unique<Item>();
    try {
      item->filter = make_feature_filter(s.name, s.params, catalog);
    } catch (const std::invalid_argument& e) {
      throw ConfigError("feature filter '" + s.name + "': " + e.what());
    }
    const FeatureFilterInfo* info = find_feature_filter(s.name, catalog);
    item->semantic = info->evidence == FeatureEvidence::kSemantic;
    reads_previous_ = reads_previous_ || info->reads_previous;
    item->verdict.want_objects = combination_ != FilterCombination::kUnion;
    (item->semantic ? semantic : geometric).push_back(s.name);
    if (item->semantic) semantic_ = static_cast<int>(filters_.size());
    filters_.push_back(std::move(item));
    names_.push_back(s.name);
    counts_.push_back({s.name, 0, 0, 0});
  }
  for (int pass = 0; pass < 2; ++pass)  // semantic filters first, each group in its configured order
    for (std::size_t f = 0; f < filters_.size(); ++f)
      if (filters_[f]->semantic == (pass == 0)) run_order_.push_back(f);
  adds_suspicion_ = !semantic.empty() && !geometric.empty();
  if (combination_ != FilterCombination::kUnion && (semantic.size() != 1 || geometric.empty())) {
    auto list = [](const std::vector<std::string>& v) {
      std::string out;
      for (const auto& x : v) out += (out.empty() ? "" : ", ") + x;
      return out.empty() ? std::string("none") : out;
    };
    throw ConfigError("filter_combination '" + options.combination +
                      "' needs exactly one semantic filter and at least one geometric one in filters; semantic: " +
                      list(semantic) + "; geometric: " + list(geometric));
  }
}

void FeatureFilterStack::classify(const FeatureFilterInput& input, std::vector<std::uint8_t>& dynamic) {
  if (!adds_suspicion_) return run(input, nullptr, dynamic);
  FeatureFilterInput copy = input;
  run(copy, &copy, dynamic);
}

void FeatureFilterStack::classify(FeatureFilterInput&& input, std::vector<std::uint8_t>& dynamic) {
  run(input, adds_suspicion_ ? &input : nullptr, dynamic);
}

void FeatureFilterStack::run(const FeatureFilterInput& input, FeatureFilterInput* writable,
                             std::vector<std::uint8_t>& dynamic) {
  const std::size_t n = input.keypoints.size();
  if (dynamic.size() != n) dynamic.assign(n, 0);
  ++frames_;
  last_rejected_ = 0;
  last_degradation_ = Degradation::kNone;
  if (filters_.empty()) return;
  bool geometric_started = false;
  for (std::size_t f : run_order_) {
    Item& item = *filters_[f];
    if (!item.semantic && !geometric_started && writable) {
      geometric_started = true;
      // What the semantic filters found is the geometric filters' suspicion
      // (added to the caller's; a mis-sized one is left for check() to report).
      std::vector<std::uint8_t>& suspected = writable->suspected_dynamic;
      if (suspected.empty()) suspected.assign(n, 0);
      if (suspected.size() == n)
        for (const auto& other : filters_)
          if (other->semantic)
            for (std::size_t i = 0; i < n; ++i)
              if (other->verdict.dynamic[i]) suspected[i] = 1;
    }
    const auto t0 = std::chrono::steady_clock::now();
    item.filter->evaluate(input, item.verdict);
    counts_[f].ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    // A third-party evaluate() may leave vectors short: treat missing entries as 0.
    item.verdict.dynamic.resize(n, 0);
    item.verdict.tested.resize(n, 0);
    FilterCount& c = counts_[f];
    auto nonzero = [](const std::vector<std::uint8_t>& v) {
      return static_cast<std::uint64_t>(std::count_if(v.begin(), v.end(), [](std::uint8_t x) { return x != 0; }));
    };
    c.frame = nonzero(item.verdict.dynamic);
    c.total += c.frame;
    c.tested += nonzero(item.verdict.tested);
  }
  std::vector<std::uint8_t> out(n, 0);
  if (combination_ == FilterCombination::kUnion) {
    for (const auto& item : filters_)
      for (std::size_t i = 0; i < n; ++i) out[i] |= item->verdict.dynamic[i] ? 1 : 0;
  } else {
    std::vector<std::uint8_t> geo(n, 0), geo_tested(n, 0);
    for (const auto& item : filters_) {
      if (item->semantic) continue;
      for (std::size_t i = 0; i < n; ++i) {
        geo[i] |= item->verdict.dynamic[i] ? 1 : 0;
        geo_tested[i] |= item->verdict.tested[i] ? 1 : 0;
      }
    }
    const FeatureFilterVerdict& sem = filters_[static_cast<std::size_t>(semantic_)]->verdict;
    // A semantic filter without objects: all its dynamic features form one object.
    std::vector<int> object(n, -1);
    int num_objects = 0;
    if (sem.object.size() == n) {
      object = sem.object;
      for (int o : object) num_objects = std::max(num_objects, o + 1);
    } else {
      for (std::size_t i = 0; i < n; ++i)
        if (sem.dynamic[i]) object[i] = 0;
      num_objects = 1;
    }
    std::vector<int> tested(static_cast<std::size_t>(num_objects), 0), outliers(tested);
    for (std::size_t i = 0; i < n; ++i) {
      if (object[i] < 0 || !geo_tested[i]) continue;
      ++tested[static_cast<std::size_t>(object[i])];
      if (geo[i]) ++outliers[static_cast<std::size_t>(object[i])];
    }
    std::vector<std::uint8_t> moving(static_cast<std::size_t>(num_objects), 0);
    for (std::size_t o = 0; o < moving.size(); ++o) {
      const bool outlying = outliers[o] >= options_.object_fraction * tested[o];
      if (combination_ == FilterCombination::kIntersection)
        moving[o] = outlying && outliers[o] >= options_.min_object_outliers;
      else
        moving[o] = !(tested[o] >= options_.min_object_tested && !outlying);
    }
    for (std::size_t i = 0; i < n; ++i) {
      const bool on_moving = object[i] >= 0 && moving[static_cast<std::size_t>(object[i])];
      out[i] = on_moving || (combination_ == FilterCombination::kPrior && geo[i]);
    }
  }
  degrade_if_needed(input, dynamic, out);
  for (std::size_t i = 0; i < n; ++i)
    if (out[i]) {
      dynamic[i] = 1;
      ++last_rejected_;
    }
  total_rejected_ += last_rejected_;
}

void FeatureFilterStack::degrade_if_needed(const FeatureFilterInput& input, const std::vector<std::uint8_t>& dynamic,
                                           std::vector<std::uint8_t>& out) {
  const std::size_t n = out.size();
  const bool has_points = input.has_map_point.size() == n;
  std::size_t available = 0, support = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (dynamic[i]) continue;  // rejected before the filters (a mask): not theirs to account for
    ++available;
    if (has_points && input.has_map_point[i]) ++support;
  }
  const auto min_support = static_cast<std::size_t>(options_.min_pose_support);
  // What a verdict leaves: its new rejections, and whether the pose keeps its support and the share is kept.
  struct Check {
    std::size_t rejected = 0;
    bool support_ok = true, share_ok = true;
  };
  auto check = [&](const std::vector<std::uint8_t>& verdict) {
    Check c;
    std::size_t support_left = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (dynamic[i]) continue;
      if (verdict[i]) {
        ++c.rejected;
      } else if (has_points && input.has_map_point[i]) {
        ++support_left;
      }
    }
    c.support_ok = support < min_support || support_left >= min_support;
    c.share_ok = options_.max_rejected_fraction >= 1.0 ||
                 static_cast<double>(c.rejected) <= options_.max_rejected_fraction * static_cast<double>(available);
    return c;
  };
  // With a map, what the tracker needs is the pose's support, whatever share
  // of the features goes (instruments may well cover most of them); without
  // one (initialisation, tracking lost), the share is all there is to bound.
  const bool share_applies = support == 0;
  const Check full = check(out);
  if (full.support_ok && (!share_applies || full.share_ok)) return;
  std::vector<std::uint8_t> semantic(n, 0);
  bool any_semantic = false;
  for (const auto& item : filters_) {
    if (!item->semantic) continue;
    any_semantic = true;
    for (std::size_t i = 0; i < n; ++i) semantic[i] |= item->verdict.dynamic[i] ? 1 : 0;
  }
  // A network's masks do not depend on a motion estimate that moving features
  // may have corrupted: the fallback before none.
  const Check sem = check(semantic);
  if (any_semantic && sem.support_ok && (!share_applies || sem.share_ok)) {
    if (semantic == out) return;  // the verdict was the semantic one: it stands
    out = std::move(semantic);
    last_degradation_ = Degradation::kSemanticOnly;
    ++semantic_only_frames_;
    kept_by_degradation_ += full.rejected - std::min(full.rejected, sem.rejected);
    return;
  }
  std::fill(out.begin(), out.end(), 0);
  last_degradation_ = Degradation::kOverruled;
  ++overruled_frames_;
  kept_by_degradation_ += full.rejected;
}

}  // namespace mspipe::slam

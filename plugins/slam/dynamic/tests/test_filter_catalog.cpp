// Where the SLAM finds its filters: the built-in catalog, filters offered by
// other plugins through the core's registry (an extension of kind
// "feature_filter"), duplicate names, the interface version, parameter texts.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <string>

#include "dynamic/filter_catalog.hpp"
#include "dynamic/filter_stack.hpp"
#include "mspipe/error.hpp"
#include "mspipe/runtime/registry.hpp"

namespace mspipe {
namespace {

using slam::find_feature_filter;
using slam::make_feature_filter;
using slam::parse_feature_filter_params;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

// A filter of this test, for the parameter tests.
class Counting : public FeatureFilter {
 public:
  explicit Counting(const Params& p) : p_(p) {}
  static FeatureFilterInfo info() {
    return {"counting",
            "test",
            {ParamSpec::real("gain", 1.0).range(0, 10), ParamSpec::integer("steps", 3).min(1),
             ParamSpec::flag("on", false), ParamSpec::integers("ids", {1}),
             ParamSpec::text("mode", "a").one_of({"a", "b"}), ParamSpec::reals("weights", {0.5, 0.5}).length(2, 2)}};
  }
  void classify(const FeatureFilterInput&, std::vector<std::uint8_t>&) override {}
  Params p_;
};

// The built-in filters and Counting, as a run's registry holds them.
const Registry& with_counting() {
  static const Registry* r = [] {
    auto* reg = new Registry;
    for (const ExtensionSpecFn fn : slam::builtin_filter_extensions()) reg->add_extension(fn, "(slam)");
    reg->add_extension(&feature_filter_extension<Counting>, "(this test)");
    return reg;
  }();
  return *r;
}

TEST(FeatureFilterCatalog, TheBuiltInFilters) {
  const ExtensionCatalog& builtin = slam::builtin_filter_catalog();
  EXPECT_EQ(builtin.extension_names(kFeatureFilterKind),
            (std::vector<std::string>{"appearance", "epipolar", "flow", "reprojection", "semantic"}));
  for (const char* name : {"epipolar", "reprojection", "appearance", "semantic", "flow"}) {
    const FeatureFilterInfo* info = find_feature_filter(name);
    ASSERT_NE(info, nullptr) << name;
    EXPECT_FALSE(info->summary.empty());
    EXPECT_TRUE(info->make);
    const ExtensionSpec* spec = builtin.find_extension(kFeatureFilterKind, name);
    ASSERT_NE(spec, nullptr);
    EXPECT_EQ(spec->params.size(), info->params.size());  // the core checks what the filter declares
  }
  EXPECT_EQ(find_feature_filter("semantic")->evidence, FeatureEvidence::kSemantic);
  EXPECT_EQ(find_feature_filter("epipolar")->evidence, FeatureEvidence::kGeometric);
  EXPECT_EQ(find_feature_filter("no_such_filter"), nullptr);
  EXPECT_EQ(find_feature_filter("counting"), nullptr);  // only in a catalog that has it
  EXPECT_NE(find_feature_filter("counting", with_counting()), nullptr);
}

TEST(FeatureFilterCatalog, AFilterFromAnotherPluginRunsInTheStackAndDuplicatesNameBothFiles) {
  Registry registry;
  registry.load_file(TEST_FILTER_PLUGIN_A);
  for (const ExtensionSpecFn fn : slam::builtin_filter_extensions()) registry.add_extension(fn, "(slam)");
  ASSERT_NE(find_feature_filter("library_a_only", registry), nullptr);
  EXPECT_EQ(registry.extension_origin(kFeatureFilterKind, "library_a_only"), TEST_FILTER_PLUGIN_A);
  const PluginInfo& plugin = registry.plugins().front();
  EXPECT_EQ(plugin.extensions.size(), 2u);  // library_a_only and shared_name

  // The plugin's filter, made from its declaration, judges features in the SLAM's stack.
  slam::FilterStackOptions options;
  options.filters = {"library_a_only"};
  options.filter_params = {"library_a_only.stride=3"};
  options.max_rejected_fraction = 1.0;
  options.min_pose_support = 0;
  options.catalog = &registry;
  slam::FeatureFilterStack stack(options);
  FeatureFilterInput input;
  input.camera.width = 64;
  input.camera.height = 48;
  input.camera.fx = input.camera.fy = 50;
  input.keypoints.resize(7);
  input.resize_to_keypoints();
  std::vector<std::uint8_t> dynamic;
  stack.classify(input, dynamic);
  EXPECT_EQ(dynamic, (std::vector<std::uint8_t>{1, 0, 0, 1, 0, 0, 1}));
  // Without the registry, the SLAM does not know the name.
  options.catalog = nullptr;
  EXPECT_NE(error_of([&] { slam::FeatureFilterStack{options}; }).find("unknown feature filter 'library_a_only'"),
            std::string::npos);

  // A second plugin offering "shared_name" is refused whole, naming both files.
  const std::string e = error_of([&] { registry.load_file(TEST_FILTER_PLUGIN_B); });
  EXPECT_NE(e.find("feature filter 'shared_name' is offered by two plugins"), std::string::npos) << e;
  EXPECT_NE(e.find(TEST_FILTER_PLUGIN_A), std::string::npos) << e;
  EXPECT_NE(e.find(TEST_FILTER_PLUGIN_B), std::string::npos) << e;
  EXPECT_THROW(registry.load_file(TEST_FILTER_PLUGIN_B), PluginConflictError);
  EXPECT_EQ(find_feature_filter("library_b_only", registry), nullptr);
  EXPECT_EQ(registry.extension_origin(kFeatureFilterKind, "shared_name"), TEST_FILTER_PLUGIN_A);
}

ExtensionSpec future_filter() {
  ExtensionSpec spec = feature_filter_extension<Counting>();
  spec.name = "from_the_future";
  spec.interface_version = kFeatureFilterInterfaceVersion + 1;
  return spec;
}

ExtensionSpec dotted_parameter() {
  ExtensionSpec spec = feature_filter_extension<Counting>();
  spec.name = "dotted";
  spec.params.push_back(ParamSpec::real("a.b", 1));
  return spec;
}

ExtensionSpec bad_name() {
  ExtensionSpec spec = feature_filter_extension<Counting>();
  spec.name = "Bad.Name";
  return spec;
}

TEST(FeatureFilterCatalog, DeclarationsAreCheckedWhenRegisteredAndTheInterfaceVersionWhenUsed) {
  Registry registry;
  EXPECT_NE(error_of([&] { registry.add_extension(&bad_name); }).find("of a-z, 0-9 and '_'"), std::string::npos);
  EXPECT_NE(error_of([&] { registry.add_extension(&dotted_parameter); }).find("'a.b'"), std::string::npos);
  EXPECT_EQ(registry.extension_names(kFeatureFilterKind), std::vector<std::string>{});
  registry.add_extension(&feature_filter_extension<Counting>);
  EXPECT_THROW(registry.add_extension(&feature_filter_extension<Counting>), PluginConflictError);
  registry.add_extension(&future_filter, "future.so");
  const std::string v = error_of([&] { find_feature_filter("from_the_future", registry); });
  EXPECT_NE(v.find("feature filter 'from_the_future' (from future.so) was built against version " +
                   std::to_string(kFeatureFilterInterfaceVersion + 1) +
                   " of the feature-filter interface, but this SLAM has version " +
                   std::to_string(kFeatureFilterInterfaceVersion)),
            std::string::npos)
      << v;
}

TEST(FeatureFilterParams, NamesFromListsAndCommaTexts) {
  const ExtensionCatalog& c = slam::builtin_filter_catalog();
  auto names = [&](const std::vector<std::string>& n) {
    return parse_extension_names(c, kFeatureFilterKind, n, slam::kFilterParamNames);
  };
  EXPECT_EQ(names({"epipolar, semantic", "reprojection"}),
            (std::vector<std::string>{"epipolar", "semantic", "reprojection"}));
  EXPECT_TRUE(names({"none"}).empty());
  EXPECT_TRUE(names({}).empty());
  EXPECT_TRUE(names({""}).empty());
  const std::string unknown = error_of([&] { names({"epipolr"}); });
  EXPECT_NE(unknown.find("filters: unknown feature filter 'epipolr' (did you mean 'epipolar'?)"), std::string::npos)
      << unknown;
  EXPECT_NE(unknown.find("registered: appearance, epipolar, flow, reprojection, semantic"), std::string::npos)
      << unknown;
  EXPECT_NE(error_of([&] { names({"epipolar,epipolar"}); }).find("'epipolar' is selected twice"), std::string::npos);
  EXPECT_NE(error_of([&] {
              names({"none", "semantic"});
            }).find("filters: 'none' cannot be combined"),
            std::string::npos);
  EXPECT_THROW(names({"nope"}), ConfigError);
}

TEST(FeatureFilterParams, TextsBecomeValidatedParams) {
  const auto sel =
      parse_feature_filter_params({"counting"},
                                  {"counting.gain=2.5", " counting.steps = 7", "counting.on=true",
                                   "counting.ids=[3, 4,5]", "counting.mode=b", "counting.weights=0.25,0.75"},
                                  with_counting());
  ASSERT_EQ(sel.size(), 1u);
  EXPECT_EQ(sel[0].name, "counting");
  const Params& p = sel[0].params;
  EXPECT_DOUBLE_EQ(p.real("gain"), 2.5);
  EXPECT_EQ(p.integer("steps"), 7);
  EXPECT_TRUE(p.flag("on"));
  EXPECT_EQ(p.integers("ids"), (std::vector<std::int64_t>{3, 4, 5}));
  EXPECT_EQ(p.text("mode"), "b");
  EXPECT_EQ(p.reals("weights"), (std::vector<double>{0.25, 0.75}));
  // Defaults when nothing is set; texts for a registered filter that is not selected are checked, then dropped.
  const auto defaults =
      parse_feature_filter_params({"counting", "epipolar"}, {"semantic.dilation_px=4"}, with_counting());
  ASSERT_EQ(defaults.size(), 2u);
  EXPECT_DOUBLE_EQ(defaults[0].params.real("gain"), 1.0);
  EXPECT_DOUBLE_EQ(defaults[1].params.real("threshold_px"), 1.0);
  // The made filter receives them.
  auto made = make_feature_filter("counting", p, with_counting());
  EXPECT_EQ(dynamic_cast<Counting&>(*made).p_.integer("steps"), 7);
}

TEST(FeatureFilterParams, EveryBadTextIsNamed) {
  auto problem = [](std::vector<std::string> texts) {
    return error_of([&] { parse_feature_filter_params({"counting"}, texts, with_counting()); });
  };
  EXPECT_NE(problem({"gain=2"}).find("filter_params 'gain=2': expected NAME.PARAM=VALUE"), std::string::npos);
  EXPECT_NE(problem({"counting.gain"}).find("expected NAME.PARAM=VALUE"), std::string::npos);
  const std::string unknown_filter = problem({"countin.gain=1"});
  EXPECT_NE(unknown_filter.find("unknown feature filter 'countin' (did you mean 'counting'?)"), std::string::npos)
      << unknown_filter;
  const std::string unknown_param = problem({"counting.gian=1"});
  EXPECT_NE(unknown_param.find("has no parameter 'gian' (did you mean 'gain'?)"), std::string::npos) << unknown_param;
  EXPECT_NE(unknown_param.find("its parameters: gain, steps, on, ids, mode, weights"), std::string::npos);
  EXPECT_NE(problem({"counting.gain=fast"}).find("'gain' must be a number, got 'fast'"), std::string::npos);
  EXPECT_NE(problem({"counting.steps=2.5"}).find("'steps' must be an integer, got '2.5'"), std::string::npos);
  EXPECT_NE(problem({"counting.on=maybe"}).find("must be true or false, got 'maybe'"), std::string::npos);
  const std::string bound = problem({"counting.gain=11"});
  EXPECT_NE(bound.find("filter_params 'counting.gain=11': parameter 'gain' = 11 is above the maximum 10"),
            std::string::npos)
      << bound;
  EXPECT_NE(problem({"counting.mode=c"}).find("is not one of: a, b"), std::string::npos);
  EXPECT_NE(problem({"counting.weights=1"}).find("has 1 elements"), std::string::npos);
  EXPECT_NE(problem({"counting.ids=[1, x]"}).find("list element must be an integer, got 'x'"), std::string::npos);
  EXPECT_NE(problem({"counting.ids=[1, 2"}).find("no closing ']'"), std::string::npos);
  EXPECT_NE(problem({"counting.gain=1", "counting.gain=2"}).find("'counting.gain' is set twice"), std::string::npos);
  // All problems in one message.
  const std::string both = problem({"counting.gain=x", "counting.steps=0"});
  EXPECT_NE(both.find("'gain' must be a number"), std::string::npos) << both;
  EXPECT_NE(both.find("'steps' = 0 is below the minimum 1"), std::string::npos) << both;
  EXPECT_THROW(parse_feature_filter_params({"counting"}, {"counting.gain=x"}, with_counting()), ConfigError);
  // make_feature_filter validates too.
  Params bad(Counting::info().params);
  bad.set("gain", 20.0);
  const std::string made = error_of([&] { make_feature_filter("counting", bad, with_counting()); });
  EXPECT_NE(made.find("feature filter 'counting': parameter 'gain' = 20 is above the maximum 10"), std::string::npos)
      << made;
  EXPECT_NE(error_of([] { make_feature_filter("nope", Params()); }).find("unknown feature filter 'nope'"),
            std::string::npos);
}

}  // namespace
}  // namespace mspipe

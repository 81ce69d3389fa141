#include <gtest/gtest.h>

#include <cmath>

#include "mspipe/error.hpp"
#include "mspipe/params.hpp"

using namespace mspipe;

TEST(ParamSpec, RangeViolationNamesFieldValueAndBound) {
  auto spec = ParamSpec::integer("features", 1000).range(100, 20000);
  EXPECT_FALSE(spec.check(ParamValue{std::int64_t{1000}}));
  auto below = spec.check(ParamValue{std::int64_t{50}});
  ASSERT_TRUE(below);
  EXPECT_EQ(*below, "parameter 'features' = 50 is below the minimum 100");
  auto above = spec.check(ParamValue{std::int64_t{30000}});
  ASSERT_TRUE(above);
  EXPECT_EQ(*above, "parameter 'features' = 30000 is above the maximum 20000");
}

TEST(ParamSpec, ExclusiveBoundAndNaN) {
  auto spec = ParamSpec::real("rate_hz", 30).greater_than(0);
  EXPECT_FALSE(spec.check(ParamValue{0.5}));
  ASSERT_TRUE(spec.check(ParamValue{0.0}));
  EXPECT_EQ(*spec.check(ParamValue{0.0}), "parameter 'rate_hz' = 0 must be greater than 0");
  EXPECT_TRUE(spec.check(ParamValue{std::nan("")}));
  EXPECT_EQ(spec.constraint_text(), "> 0");
}

TEST(ParamSpec, AllowedValuesAndListLength) {
  auto mode = ParamSpec::text("mode", "stereo").one_of({"monocular", "stereo"});
  EXPECT_FALSE(mode.check(ParamValue{std::string("stereo")}));
  EXPECT_EQ(*mode.check(ParamValue{std::string("rgb")}), "parameter 'mode' = rgb is not one of: monocular, stereo");

  auto origin = ParamSpec::reals("origin", {0, 0, 0}).length(3, 3);
  EXPECT_FALSE(origin.check(ParamValue{std::vector<double>{1, 2, 3}}));
  auto bad = origin.check(ParamValue{std::vector<double>{1, 2}});
  ASSERT_TRUE(bad);
  EXPECT_NE(bad->find("has 2 elements, expected 3 elements"), std::string::npos) << *bad;

  auto levels = ParamSpec::integers("levels", {8}).min(1);
  EXPECT_TRUE(levels.check(ParamValue{std::vector<std::int64_t>{8, 0}}));
}

TEST(ParamSpec, TypeMismatchAndRequired) {
  auto spec = ParamSpec::real("ratio");
  EXPECT_TRUE(spec.required());
  EXPECT_EQ(*spec.check(ParamValue{}), "parameter 'ratio' is required");
  EXPECT_TRUE(spec.check(ParamValue{std::string("x")}));
  auto opt = ParamSpec::real("gate").optional();
  EXPECT_FALSE(opt.required());
  EXPECT_FALSE(opt.check(ParamValue{}));
}

TEST(Params, DefaultsAccessorsAndMisuse) {
  std::vector<ParamSpec> schema = {ParamSpec::integer("n", 3), ParamSpec::real("x", 1.5), ParamSpec::text("s", "a"),
                                   ParamSpec::real("g").optional()};
  Params p(schema);
  EXPECT_EQ(p.integer("n"), 3);
  EXPECT_DOUBLE_EQ(p.real("x"), 1.5);
  EXPECT_DOUBLE_EQ(p.real("n"), 3.0);  // an int reads as a real
  EXPECT_EQ(p.text("s"), "a");
  EXPECT_FALSE(p.has("g"));
  EXPECT_THROW(p.real("g"), UsageError);
  EXPECT_THROW(p.text("n"), UsageError);
  EXPECT_THROW(p.integer("missing"), UsageError);
  EXPECT_TRUE(validate_params(schema, p).empty());
  p.set("n", std::string("three"));
  p.set("extra", true);
  const auto problems = validate_params(schema, p);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0], "unknown parameter 'extra'");
}

TEST(Params, FormatValue) {
  EXPECT_EQ(format_value(ParamValue{std::vector<std::string>{"cam0", "a b"}}), "[cam0, \"a b\"]");
  EXPECT_EQ(format_value(ParamValue{true}), "true");
  EXPECT_EQ(format_value(ParamValue{0.25}), "0.25");
}

TEST(ParamText, OneReadingForEverySourceOfText) {
  // Pipelines, --set, filter parameters and procedure files read scalars
  // through this one function (they disagreed on "1"/"0" and on "nan").
  using mspipe::ParamType;
  using mspipe::ParamValue;
  using mspipe::parse_param_scalar;
  for (const char* t : {"true", "Yes", "ON"}) EXPECT_EQ(parse_param_scalar(ParamType::kBool, t), ParamValue{true}) << t;
  for (const char* t : {"false", "no", "Off"})
    EXPECT_EQ(parse_param_scalar(ParamType::kBool, t), ParamValue{false}) << t;
  std::string wanted;
  for (const char* t : {"1", "0", "", "maybe"}) {
    EXPECT_FALSE(parse_param_scalar(ParamType::kBool, t, &wanted)) << t;
    EXPECT_EQ(wanted, "true or false");
  }
  EXPECT_EQ(parse_param_scalar(ParamType::kInt, "-42"), ParamValue{std::int64_t{-42}});
  for (const char* t : {"2.5", "12abc", "", "99999999999999999999"}) {
    EXPECT_FALSE(parse_param_scalar(ParamType::kInt, t, &wanted)) << t;
    EXPECT_EQ(wanted, "an integer");
  }
  EXPECT_EQ(parse_param_scalar(ParamType::kReal, "1.5e-3"), ParamValue{1.5e-3});
  for (const char* t : {"nan", "inf", "-Infinity", "1e999", "1.5x", ""}) {
    EXPECT_FALSE(parse_param_scalar(ParamType::kReal, t, &wanted)) << t;
    EXPECT_EQ(wanted, "a number");
  }
  EXPECT_EQ(parse_param_scalar(ParamType::kString, " a b "), ParamValue{std::string(" a b ")});
  EXPECT_EQ(parse_param_scalar(ParamType::kPath, "x/y.png"), ParamValue{std::string("x/y.png")});
  EXPECT_FALSE(parse_param_scalar(ParamType::kRealList, "[1, 2]"));
}

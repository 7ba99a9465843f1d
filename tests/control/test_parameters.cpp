// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include "morepucks/control/parameters.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/json_reader.hpp"

#include "support/test_support.hpp"

namespace morepucks::control {
namespace {

std::vector<ParamSpec> specs() {
  return {ParamSpec::real("gain_1_s", 1.0, 0.0, 10.0, "1/s", "gain"), ParamSpec::integer("hops", 2, 0, 8, "hop limit"),
          ParamSpec::boolean("enabled", true, "switch"), ParamSpec::text("shape", "ring", {"ring", "line"}, "shape"),
          ParamSpec::realList("xy", {0.0, 1.0}, 2, 4, -1.0, 1.0, "m", "points")};
}

TEST(Parameters, DefaultsFillIn) {
  const ParamSet p = ParamSet::resolve(specs(), {{"gain_1_s", 2.5}}, "test");
  EXPECT_DOUBLE_EQ(p.real("gain_1_s"), 2.5);
  EXPECT_EQ(p.integer("hops"), 2);
  EXPECT_TRUE(p.boolean("enabled"));
  EXPECT_EQ(p.text("shape"), "ring");
  EXPECT_EQ(p.realList("xy").size(), 2U);
}

TEST(Parameters, IntegersAreAcceptedForReals) {
  const ParamSet p = ParamSet::resolve(specs(), {{"gain_1_s", std::int64_t{3}}}, "test");
  EXPECT_DOUBLE_EQ(p.real("gain_1_s"), 3.0);
}

TEST(Parameters, UnknownNameWrongTypeAndRangeAreRejected) {
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs(), {{"gain", 1.0}}, "ctl"), ParameterError,
                              "controller \"ctl\": unknown parameter \"gain\" (declared: gain_1_s, hops");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs(), {{"gain_1_s", 11.0}}, "ctl"), ParameterError,
                              "parameter \"gain_1_s\": value 11 is outside [0, 10] 1/s");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs(), {{"hops", 2.5}}, "ctl"), ParameterError,
                              "expected an integer");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs(), {{"shape", std::string("star")}}, "ctl"), ParameterError,
                              "\"star\" is not one of ring, line");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs(), {{"xy", std::vector<double>{1.0}}}, "ctl"), ParameterError,
                              "list has 1 values, expected 2 to 4");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs(), {{"xy", std::vector<double>{0.0, 2.0}}}, "ctl"),
                              ParameterError, "element 1 = 2 is outside");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs(), {{"gain_1_s", std::nan("")}}, "ctl"), ParameterError,
                              "outside");
}

TEST(Parameters, FromJsonCarriesThePointer) {
  const auto doc =
      JsonDocument::parse(R"({"params": {"gain_1_s": 0.5, "shape": "line", "xy": [0.1, 0.2, 0.3]}})", "p.json");
  const ParamSet p = ParamSet::fromJson(specs(), doc.root().at("params"), "ctl");
  EXPECT_EQ(p.text("shape"), "line");
  EXPECT_EQ(p.realList("xy").size(), 3U);
  const auto bad = JsonDocument::parse(R"({"params": {"gain_1_s": 50}})", "q.json");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::fromJson(specs(), bad.root().at("params"), "ctl"), ConfigError,
                              "q.json: /params/gain_1_s: parameter \"gain_1_s\" of controller \"ctl\": value 50");
  const auto typo = JsonDocument::parse(R"({"params": {"gian_1_s": 1}})", "r.json");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::fromJson(specs(), typo.root().at("params"), "ctl"), ConfigError,
                              "/params/gian_1_s: unknown parameter");
}

TEST(Parameters, ToJsonRoundTrip) {
  const ParamSet p = ParamSet::resolve(specs(), {{"hops", std::int64_t{5}}}, "ctl");
  const auto j = p.toJson();
  EXPECT_EQ(j.at("hops").get<int>(), 5);
  EXPECT_EQ(j.at("shape").get<std::string>(), "ring");
}

class Dummy final : public ControlFunction {
 public:
  explicit Dummy(const ParamSet& /*p*/) {}
  ControlOutput step(const ControlInput& /*in*/) override { return {}; }
};

TEST(Registry, DuplicateAndEmptyNamesAreRejected) {
  auto& registry = ControllerRegistry::instance();
  auto factory = [](const ParamSet& p) -> std::unique_ptr<ControlFunction> { return std::make_unique<Dummy>(p); };
  registry.add(
      ControllerInfo{{"test_dummy_unique", "test", "dummy", ViewScope::neighbourhood, CommandKind::velocity}, {}},
      factory);
  EXPECT_NE(registry.find("test_dummy_unique"), nullptr);
  MOREPUCKS_EXPECT_THROW_WITH(
      registry.add(
          ControllerInfo{{"test_dummy_unique", "test", "dummy", ViewScope::neighbourhood, CommandKind::velocity}, {}},
          factory),
      InvalidArgument, "registered twice");
  EXPECT_THROW(
      registry.add(ControllerInfo{{"", "test", "", ViewScope::neighbourhood, CommandKind::velocity}, {}}, factory),
      InvalidArgument);
  MOREPUCKS_EXPECT_THROW_WITH(registry.create("no_such_controller", ParamSet{}), Error, "unknown controller");
  EXPECT_EQ(registry.find("no_such_controller"), nullptr);
}

}  // namespace
}  // namespace morepucks::control

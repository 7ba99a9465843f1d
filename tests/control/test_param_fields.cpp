// SPDX-License-Identifier: GPL-3.0-or-later
// Typed parameter declarations: one fields() list yields the ParamSpecs and the typed values, and
// the registry generates a controller's declarations from its Params struct.
#include <optional>

#include <gtest/gtest.h>

#include "morepucks/control/param_fields.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/json_reader.hpp"

#include "support/test_support.hpp"

namespace morepucks::control {
namespace {

enum class Mode { slow, fast };

/// A shared group, declared with a doc its user chooses.
struct Limits {
  double max_speed_m_s;
  int hops;
  void fields(ParamFields& f, const std::string& speed_doc) {
    f.real(max_speed_m_s, "max_speed_m_s", 0.1, 0.0, 1.0, "m/s", speed_doc);
    f.integer(hops, "hops", 2, 0, 8, "hop limit");
  }
};

struct Every {
  Vec2 goal_m;
  std::int64_t count;
  bool enabled;
  std::string label;
  std::string shape;
  Mode mode;
  std::optional<Mode> override_mode;
  std::vector<double> xy_m;
  Limits limits;
  void fields(ParamFields& f) {
    f.real(goal_m.x, "goal_x_m", 1.0, -2.0, 2.0, "m", "goal x");
    f.real(goal_m.y, "goal_y_m", 0.75, -2.0, 2.0, "m", "goal y");
    f.integer(count, "count", 400, 3, 100000, "sample count");
    f.boolean(enabled, "enabled", true, "switch");
    f.text(label, "label", "", {}, "free text");
    f.text(shape, "shape", "ring", {"ring", "line"}, "desired shape");
    f.choice(mode, "mode", Mode::fast, {{"slow", Mode::slow}, {"fast", Mode::fast}}, "speed mode");
    f.choice(override_mode, "override", std::nullopt,
             {{"none", std::nullopt}, {"slow", Mode::slow}, {"fast", Mode::fast}}, "optional mode");
    f.realList(xy_m, "xy_m", {0.0, 1.0}, 2, 4, -1.0, 1.0, "m", "points");
    limits.fields(f, "speed cap");
  }
};

void expectSpec(const ParamSpec& s, const std::string& name, ParamType type, const ParamValue& default_value,
                double min, double max, const std::string& unit, const std::string& doc) {
  SCOPED_TRACE(name);
  EXPECT_EQ(s.name, name);
  EXPECT_EQ(s.type, type);
  EXPECT_EQ(s.default_value, default_value);
  EXPECT_EQ(s.min, min);
  EXPECT_EQ(s.max, max);
  EXPECT_EQ(s.unit, unit);
  EXPECT_EQ(s.doc, doc);
}

TEST(ParamFields, DeclarationGivesTheSpecsInOrder) {
  const auto specs = paramSpecs<Every>();
  ASSERT_EQ(specs.size(), 11U);
  const double inf = std::numeric_limits<double>::infinity();
  expectSpec(specs[0], "goal_x_m", ParamType::real, 1.0, -2.0, 2.0, "m", "goal x");
  expectSpec(specs[1], "goal_y_m", ParamType::real, 0.75, -2.0, 2.0, "m", "goal y");
  expectSpec(specs[2], "count", ParamType::integer, std::int64_t{400}, 3.0, 100000.0, "", "sample count");
  expectSpec(specs[3], "enabled", ParamType::boolean, true, -inf, inf, "", "switch");
  expectSpec(specs[4], "label", ParamType::text, std::string(), -inf, inf, "", "free text");
  EXPECT_TRUE(specs[4].choices.empty());
  expectSpec(specs[5], "shape", ParamType::text, std::string("ring"), -inf, inf, "", "desired shape");
  EXPECT_EQ(specs[5].choices, (std::vector<std::string>{"ring", "line"}));
  expectSpec(specs[6], "mode", ParamType::text, std::string("fast"), -inf, inf, "", "speed mode");
  EXPECT_EQ(specs[6].choices, (std::vector<std::string>{"slow", "fast"}));
  expectSpec(specs[7], "override", ParamType::text, std::string("none"), -inf, inf, "", "optional mode");
  EXPECT_EQ(specs[7].choices, (std::vector<std::string>{"none", "slow", "fast"}));
  expectSpec(specs[8], "xy_m", ParamType::real_list, std::vector<double>{0.0, 1.0}, -1.0, 1.0, "m", "points");
  EXPECT_EQ(specs[8].min_size, 2U);
  EXPECT_EQ(specs[8].max_size, 4U);
  expectSpec(specs[9], "max_speed_m_s", ParamType::real, 0.1, 0.0, 1.0, "m/s", "speed cap");
  expectSpec(specs[10], "hops", ParamType::integer, std::int64_t{2}, 0.0, 8.0, "", "hop limit");
}

TEST(ParamFields, SpecsEqualTheFactoryDeclarations) {
  // The same declarations written with the ParamSpec factories, compared as the JSON the CLI prints.
  const std::vector<ParamSpec> by_hand = {
      ParamSpec::real("goal_x_m", 1.0, -2.0, 2.0, "m", "goal x"),
      ParamSpec::real("goal_y_m", 0.75, -2.0, 2.0, "m", "goal y"),
      ParamSpec::integer("count", 400, 3, 100000, "sample count"),
      ParamSpec::boolean("enabled", true, "switch"),
      ParamSpec::text("label", "", {}, "free text"),
      ParamSpec::text("shape", "ring", {"ring", "line"}, "desired shape"),
      ParamSpec::text("mode", "fast", {"slow", "fast"}, "speed mode"),
      ParamSpec::text("override", "none", {"none", "slow", "fast"}, "optional mode"),
      ParamSpec::realList("xy_m", {0.0, 1.0}, 2, 4, -1.0, 1.0, "m", "points"),
      ParamSpec::real("max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed cap"),
      ParamSpec::integer("hops", 2, 0, 8, "hop limit")};
  const auto specs = paramSpecs<Every>();
  ASSERT_EQ(specs.size(), by_hand.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    EXPECT_EQ(toJson(specs[i]), toJson(by_hand[i])) << by_hand[i].name;
  }
}

TEST(ParamFields, DefaultsArriveTyped) {
  const Every d = defaultParams<Every>();
  EXPECT_EQ(d.goal_m.x, 1.0);
  EXPECT_EQ(d.goal_m.y, 0.75);
  EXPECT_EQ(d.count, 400);
  EXPECT_TRUE(d.enabled);
  EXPECT_EQ(d.shape, "ring");
  EXPECT_EQ(d.mode, Mode::fast);
  EXPECT_FALSE(d.override_mode.has_value());
  EXPECT_EQ(d.xy_m, (std::vector<double>{0.0, 1.0}));
  EXPECT_EQ(d.limits.max_speed_m_s, 0.1);
  EXPECT_EQ(d.limits.hops, 2);
}

TEST(ParamFields, GivenValuesArriveTyped) {
  const ParamSet set = ParamSet::resolve(paramSpecs<Every>(),
                                         {{"goal_y_m", -1.5},
                                          {"count", std::int64_t{7}},
                                          {"enabled", false},
                                          {"label", std::string("abc")},
                                          {"shape", std::string("line")},
                                          {"mode", std::string("slow")},
                                          {"override", std::string("fast")},
                                          {"xy_m", std::vector<double>{0.5, -0.5, 0.25}},
                                          {"hops", std::int64_t{8}}},
                                         "ctl");
  const Every p = readParams<Every>(set);
  EXPECT_EQ(p.goal_m.x, 1.0);
  EXPECT_EQ(p.goal_m.y, -1.5);
  EXPECT_EQ(p.count, 7);
  EXPECT_FALSE(p.enabled);
  EXPECT_EQ(p.label, "abc");
  EXPECT_EQ(p.shape, "line");
  EXPECT_EQ(p.mode, Mode::slow);
  EXPECT_EQ(p.override_mode, std::optional<Mode>(Mode::fast));
  EXPECT_EQ(p.xy_m, (std::vector<double>{0.5, -0.5, 0.25}));
  EXPECT_EQ(p.limits.max_speed_m_s, 0.1);
  EXPECT_EQ(p.limits.hops, 8);
}

TEST(ParamFields, TyposWrongTypesAndRangesAreRefusedWithTheUsualErrors) {
  const auto specs = paramSpecs<Every>();
  MOREPUCKS_EXPECT_THROW_WITH(
      ParamSet::resolve(specs, {{"goal_z_m", 1.0}}, "ctl"), ParameterError,
      "controller \"ctl\": unknown parameter \"goal_z_m\" (declared: goal_x_m, goal_y_m, count");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs, {{"goal_x_m", 2.5}}, "ctl"), ParameterError,
                              "controller \"ctl\": parameter \"goal_x_m\": value 2.5 is outside [-2, 2] m");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs, {{"hops", std::int64_t{9}}}, "ctl"), ParameterError,
                              "parameter \"hops\": value 9 is outside [0, 8]");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs, {{"count", 2.5}}, "ctl"), ParameterError,
                              "parameter \"count\": expected an integer");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs, {{"mode", std::string("medium")}}, "ctl"), ParameterError,
                              "parameter \"mode\": \"medium\" is not one of slow, fast");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::resolve(specs, {{"enabled", 1.0}}, "ctl"), ParameterError,
                              "parameter \"enabled\": expected true or false");
  const auto doc = JsonDocument::parse(R"({"params": {"mode": 3}})", "p.json");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::fromJson(specs, doc.root().at("params"), "ctl"), ConfigError,
                              "p.json: /params/mode");
  const auto typo = JsonDocument::parse(R"({"params": {"xy": [0.1, 0.2]}})", "q.json");
  MOREPUCKS_EXPECT_THROW_WITH(ParamSet::fromJson(specs, typo.root().at("params"), "ctl"), ConfigError,
                              "q.json: /params/xy: unknown parameter \"xy\" of controller \"ctl\"");
}

struct Clash {
  double max_speed_m_s;
  Limits limits;
  void fields(ParamFields& f) {
    f.real(max_speed_m_s, "max_speed_m_s", 0.2, 0.0, 1.0, "m/s", "own cap");
    limits.fields(f, "group cap");
  }
};

TEST(ParamFields, AGroupClashingWithAFieldIsRefused) {
  MOREPUCKS_EXPECT_THROW_WITH(paramSpecs<Clash>(), InvalidArgument, "parameter \"max_speed_m_s\" is declared twice");
}

class TypedProbe final : public ControlFunction {
 public:
  struct Params {
    double gain_1_s;
    Mode mode;
    void fields(ParamFields& f) {
      f.real(gain_1_s, "gain_1_s", 0.5, 0.0, 50.0, "1/s", "gain k");
      f.choice(mode, "mode", Mode::slow, {{"slow", Mode::slow}, {"fast", Mode::fast}}, "speed mode");
    }
  };
  explicit TypedProbe(const Params& p) : p_(p) {}
  static ControllerDescription describe() {
    return {"test_typed_probe", "test", "typed probe", ViewScope::neighbourhood, CommandKind::velocity};
  }
  ControlOutput step(const ControlInput& /*in*/) override {
    ControlOutput out;
    out.command = Command::velocity({p_.gain_1_s, p_.mode == Mode::fast ? 1.0 : 0.0});
    return out;
  }

 private:
  Params p_;
};

Vec2 commandOf(const std::string& name, const std::map<std::string, ParamValue>& given) {
  auto& registry = ControllerRegistry::instance();
  auto f = registry.create(name, registry.resolve(name, given));
  const ControlOutput out = f->step(ControlInput{});
  return out.command.planar;
}

TEST(ParamFields, TheRegistrarGeneratesTheParametersFromTheParamsStruct) {
  const ControllerRegistrar<TypedProbe> typed;
  auto& registry = ControllerRegistry::instance();
  ASSERT_NE(registry.find("test_typed_probe"), nullptr);
  const auto& params = registry.find("test_typed_probe")->params;
  ASSERT_EQ(params.size(), 2U);
  EXPECT_EQ(toJson(params[0]), toJson(ParamSpec::real("gain_1_s", 0.5, 0.0, 50.0, "1/s", "gain k")));
  EXPECT_EQ(toJson(params[1]), toJson(ParamSpec::text("mode", "slow", {"slow", "fast"}, "speed mode")));
  EXPECT_EQ(commandOf("test_typed_probe", {}), (Vec2{0.5, 0.0}));
  EXPECT_EQ(commandOf("test_typed_probe", {{"gain_1_s", 2.0}, {"mode", std::string("fast")}}), (Vec2{2.0, 1.0}));
  MOREPUCKS_EXPECT_THROW_WITH(registry.resolve("test_typed_probe", {{"gain_1_s", 51.0}}), ParameterError,
                              "controller \"test_typed_probe\": parameter \"gain_1_s\": value 51 is outside [0, 50]");
}

}  // namespace
}  // namespace morepucks::control

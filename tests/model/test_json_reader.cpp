// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include "morepucks/model/arena.hpp"
#include "morepucks/model/json_reader.hpp"

#include "support/test_support.hpp"

namespace morepucks {
namespace {

TEST(JsonReader, ReadsTypedFieldsWithDefaults) {
  const auto doc = JsonDocument::parse(R"({"a": 1.5, "n": 3, "flag": true, "s": "x", "v": [1, 2]})", "t.json");
  const JsonNode r = doc.root();
  r.expectObject({"a", "n", "flag", "s", "v"});
  EXPECT_DOUBLE_EQ(r.number("a"), 1.5);
  EXPECT_EQ(r.integer("n", 0, 0, 10), 3);
  EXPECT_TRUE(r.boolean("flag", false));
  EXPECT_EQ(r.string("s"), "x");
  EXPECT_DOUBLE_EQ(r.number("missing", 7.0, 0.0, 10.0), 7.0);
  EXPECT_DOUBLE_EQ(r.at("v").asVec2().y, 2.0);
}

TEST(JsonReader, UnknownFieldIsAnErrorWithItsPointer) {
  const auto doc = JsonDocument::parse(R"({"arena": {"width_m": 2.0, "widht_m": 3.0}})", "scenario.json");
  try {
    arenaFromJson(doc.root().at("arena"));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.source(), "scenario.json");
    EXPECT_EQ(e.pointer(), "/arena/widht_m");
    EXPECT_NE(std::string(e.what()).find("unknown field \"widht_m\""), std::string::npos) << e.what();
  }
}

TEST(JsonReader, WrongTypeAndRangeNameFieldAndExpectation) {
  const auto doc = JsonDocument::parse(R"({"robots": [{"x": "abc"}, {"x": 12}]})", "f.json");
  const auto robots = doc.root().at("robots").elements();
  MOREPUCKS_EXPECT_THROW_WITH(robots[0].number("x"), ConfigError, "f.json: /robots/0/x: expected a number, got string");
  MOREPUCKS_EXPECT_THROW_WITH(robots[1].number("x", 0.0, 1.0), ConfigError, "/robots/1/x: expected a number in [0, 1]");
  MOREPUCKS_EXPECT_THROW_WITH(robots[1].number("y"), ConfigError, "/robots/1/y: required field is missing");
  MOREPUCKS_EXPECT_THROW_WITH(robots[1].at("x").asInteger(0, 5), ConfigError, "expected an integer in [0, 5]");
}

TEST(JsonReader, SyntaxErrorReportsLineAndColumn) {
  MOREPUCKS_EXPECT_THROW_WITH(JsonDocument::parse("{\n  \"a\": 1,\n  \"b\": ]\n}", "bad.json"), ConfigError,
                              "bad.json: /: invalid JSON at line 3");
}

TEST(JsonReader, ANumberBeyondDoubleRangeIsAConfigErrorWithItsPlace) {
  // Found by fuzz_vision_config: the JSON library's out_of_range escaped as a foreign exception.
  MOREPUCKS_EXPECT_THROW_WITH(JsonDocument::parse("{\n  \"a\": 1e3080\n}", "big.json"), ConfigError,
                              "big.json: /: invalid JSON at line 2, column 8: the number 1e3080 is out of range");
}

TEST(JsonReader, MissingFileIsNamed) {
  MOREPUCKS_EXPECT_THROW_WITH(JsonDocument::loadFile("/nonexistent/x.json"), ConfigError,
                              "/nonexistent/x.json: /: cannot open file");
}

TEST(JsonReader, PointerTokensAreEscaped) {
  const auto doc = JsonDocument::parse(R"({"a/b": {"c~d": "x"}})", "e.json");
  MOREPUCKS_EXPECT_THROW_WITH(doc.root().at("a/b").at("c~d").asNumber(), ConfigError, "/a~1b/c~0d");
}

TEST(JsonReader, ArenaObstacles) {
  const auto doc = JsonDocument::parse(
      R"({"width_m": 2, "height_m": 1.5, "obstacles": [{"circle": {"center_m": [1, 0.7], "radius_m": 0.1}},
          {"polygon": {"vertices_m": [[0.1, 0.1], [0.3, 0.1], [0.2, 0.3]]}}]})",
      "a.json");
  const Arena a = arenaFromJson(doc.root());
  ASSERT_EQ(a.obstacles.size(), 2U);
  EXPECT_TRUE(std::holds_alternative<CircleObstacle>(a.obstacles[0]));
  const auto bad =
      JsonDocument::parse(R"({"obstacles": [{"polygon": {"vertices_m": [[0, 0], [1, 1], [2, 2]]}}]})", "b.json");
  MOREPUCKS_EXPECT_THROW_WITH(arenaFromJson(bad.root()), ConfigError,
                              "/obstacles/0/polygon/vertices_m: polygon has zero area");
}

}  // namespace
}  // namespace morepucks

// The field lists of config structs (fields.hpp): one list gives the reader, the writer and the
// allowed keys. Checked on a struct with every kind of field against hand-written JSON and exact
// messages, not against the archives themselves.
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "smctune/fields.hpp"
#include "smctune/types.hpp"

namespace smctune {

enum class Colour { red, green, blue };
inline constexpr EnumName<Colour> kColours[] = {{Colour::red, "red"}, {Colour::green, "green"}, {Colour::blue, "blue"}};
constexpr const auto& enum_names(Colour) { return kColours; }

namespace {

using nlohmann::json;

struct Inner {
  double x = 1.5;
  int n = 3;
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("x", s.x);
    a("n", s.n);
  }
};

struct Outer {
  std::string name = "default";
  bool on = false;
  std::uint64_t seed = 1;
  long count = 10;
  Vec3 v = Vec3(1, 2, 3);
  Vec6 joints = Vec6::Zero();
  Mat3 R = Mat3::Identity();
  Colour colour = Colour::green;
  Inner inner;
  std::optional<double> extra;
  double grouped_a = 0.25, grouped_b = 0.5;
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("name", s.name);
    a("on", s.on);
    a("seed", s.seed);
    a("count", s.count);
    a("v", s.v);
    a("joints", per_joint(s.joints));
    a("R", s.R);
    a("colour", s.colour);
    a("inner", s.inner);
    a("extra", s.extra);
    a.group("group", [&](auto& g) {
      g("a", s.grouped_a);
      g("b", s.grouped_b);
    });
  }
};

std::string error_of(const json& doc, Presence presence = Presence::optional, Outer base = {}) {
  try {
    read_fields(doc, Where("f.json", "outer"), base, presence);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

const json kFull = json::parse(R"({
  "name": "arm", "on": true, "seed": 18446744073709551557, "count": -4, "v": [0.5, -1, 2.25],
  "joints": [1, 2, 3, 4, 5, 6], "R": [[0, -1, 0], [1, 0, 0], [0, 0, 1]], "colour": "blue",
  "inner": {"x": -2.5, "n": 7}, "extra": 0.125, "group": {"a": 1, "b": 2}})");

TEST(Fields, ReadsEveryKindOfFieldFromHandWrittenJson) {
  Outer o;
  read_fields(kFull, Where("f.json"), o, Presence::required);
  EXPECT_EQ(o.name, "arm");
  EXPECT_TRUE(o.on);
  EXPECT_EQ(o.seed, 18446744073709551557ULL);  // above 2^63: the whole unsigned range
  EXPECT_EQ(o.count, -4);
  EXPECT_EQ(o.v, Vec3(0.5, -1, 2.25));
  EXPECT_EQ(o.joints, (Vec6() << 1, 2, 3, 4, 5, 6).finished());
  EXPECT_EQ(o.R(0, 1), -1);
  EXPECT_EQ(o.R(1, 0), 1);
  EXPECT_EQ(o.R(2, 2), 1);
  EXPECT_EQ(o.colour, Colour::blue);
  EXPECT_EQ(o.inner.x, -2.5);
  EXPECT_EQ(o.inner.n, 7);
  ASSERT_TRUE(o.extra);
  EXPECT_EQ(*o.extra, 0.125);
  EXPECT_EQ(o.grouped_a, 1);
  EXPECT_EQ(o.grouped_b, 2);
}

TEST(Fields, WritesWhatItReadsThroughText) {
  Outer o;
  read_fields(kFull, Where("f.json"), o, Presence::required);
  EXPECT_EQ(json::parse(to_json_fields(o).dump()), kFull);
  // an unset optional is not written; a set one is
  Outer d;
  const json j = to_json_fields(d);
  EXPECT_FALSE(j.contains("extra"));
  EXPECT_EQ(j.size(), kFull.size() - 1);
  EXPECT_EQ(j.at("colour"), "green");
  EXPECT_EQ(j.at("joints"), json::array({0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(j.at("group"), json::parse(R"({"a": 0.25, "b": 0.5})"));
}

TEST(Fields, AConfigKeepsTheBaseForMissingKeys) {
  Outer base;
  base.count = 99;
  base.inner.n = 5;
  Outer o = base;
  read_fields(json::parse(R"({"name": "x", "joints": 0.5, "inner": {"x": 4}, "group": {"b": 8}})"), Where("f.json"), o);
  EXPECT_EQ(o.name, "x");
  EXPECT_EQ(o.count, 99);
  EXPECT_EQ(o.joints, Vec6::Constant(0.5));  // one number for every joint
  EXPECT_EQ(o.inner.x, 4);
  EXPECT_EQ(o.inner.n, 5);
  EXPECT_EQ(o.grouped_a, 0.25);
  EXPECT_EQ(o.grouped_b, 8);
  EXPECT_FALSE(o.extra);
}

TEST(Fields, MessagesNameTheFileThePathAndTheValue) {
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "cuont": 3})")),
            "f.json: outer.cuont: unknown key (allowed: name, on, seed, count, v, joints, R, colour, inner, extra, "
            "group) (got 3)");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "inner": {"y": 1}})")),
            "f.json: outer.inner.y: unknown key (allowed: x, n) (got 1)");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "group": {"c": true}})")),
            "f.json: outer.group.c: unknown key (allowed: a, b) (got true)");
  EXPECT_EQ(error_of(json::parse(R"({"on": true})")), "f.json: outer.name: is required (got nothing)");
  EXPECT_EQ(error_of(json::parse(R"({"name": 3})")), "f.json: outer.name: must be a string (got 3)");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "on": 1})")), "f.json: outer.on: must be true or false (got 1)");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "seed": -1})")),
            "f.json: outer.seed: must be a non-negative integer (at most 2^64-1) (got -1)");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "inner": {"n": 1.5}})")),
            "f.json: outer.inner.n: must be an integer (got 1.5)");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "inner": {"n": 4294967296}})")),
            "f.json: outer.inner.n: must be in [-2147483648, 2147483647] (got 4294967296)");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "count": 18446744073709551615})")),
            "f.json: outer.count: must be in [-9223372036854775808, 9223372036854775807] (got 18446744073709551615)");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "v": [1, 2]})")),
            "f.json: outer.v: must be an array of 3 elements (got an array of 2)");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "v": [1, "2", 3]})")), "f.json: outer.v[1]: must be a number (got \"2\")");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "joints": [1, 2]})")),
            "f.json: outer.joints: must be a number or an array of 6 numbers (got [1,2])");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "R": [[1, 0, 0], [0, 1], [0, 0, 1]]})")),
            "f.json: outer.R[1]: must be an array of 3 numbers (got [0,1])");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "colour": "mauve"})")),
            "f.json: outer.colour: must be \"red\", \"green\" or \"blue\" (got \"mauve\")");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "colour": 2})")),
            "f.json: outer.colour: must be \"red\", \"green\" or \"blue\" (got 2)");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "inner": [1]})")), "f.json: outer.inner: must be an object (got [1])");
  EXPECT_EQ(error_of(json::parse("[1]")), "f.json: outer: must be an object (got [1])");
  EXPECT_EQ(error_of(json::parse(R"({"name": "x", "extra": "1"})")), "f.json: outer.extra: must be a number (got \"1\")");
}

TEST(Fields, AResultFileNeedsEveryKeyButTheOptionalOnes) {
  json missing = kFull;
  missing["inner"].erase("n");
  EXPECT_EQ(error_of(missing, Presence::required), "f.json: outer.inner.n: is required (got nothing)");
  missing = kFull;
  missing["group"].erase("a");
  EXPECT_EQ(error_of(missing, Presence::required), "f.json: outer.group.a: is required (got nothing)");
  json no_extra = kFull;
  no_extra.erase("extra");
  EXPECT_EQ(error_of(no_extra, Presence::required), "no error");
  EXPECT_EQ(error_of(no_extra, Presence::optional), "no error");
}

TEST(Fields, WhereBuildsPathsAndChecksRanges) {
  const Where top("f.json");
  EXPECT_EQ(top.field(), "(top level)");
  EXPECT_EQ((top / "a").path(), "a");
  EXPECT_EQ(((top / "a")[2] / "b").path(), "a[2].b");
  try {
    (Where("f.json", "x") / "y").check_range(2, 0, 1, true);
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "f.json: x.y: must be in (0, 1] (got 2)");
  }
  EXPECT_NO_THROW(Where("f.json", "x").check_range(1, 0, 1, true));
}

// ---- containers and variants ---------------------------------------------------------------------

struct Uniform {
  static constexpr const char* kVariantKey = "distribution";
  static constexpr const char* kTag = "uniform";
  double min = 0, max = 1;
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("min", s.min);
    a("max", s.max);
  }
};
struct Normal {
  static constexpr const char* kVariantKey = "distribution";
  static constexpr const char* kTag = "normal";
  double mean = 0, sd = 1;
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a.required("mean", s.mean);
    a("sd", s.sd);
  }
};
using Draw = std::variant<double, Uniform, Normal>;
using Shape = std::variant<Uniform, Normal>;  // no plain alternative

struct Lists {
  std::vector<double> xs;
  std::vector<Inner> inners;
  std::map<std::string, int> counts;
  std::map<std::string, Inner> named;
  Draw draw = 0.0;
  std::vector<Draw> draws;
  std::optional<Shape> shape;
  std::optional<std::vector<Colour>> colours;
  static constexpr bool kHasFields = true;
  template <class Self, class Archive>
  static void fields(Self& s, Archive& a) {
    a("xs", s.xs);
    a("inners", s.inners);
    a("counts", s.counts);
    a("named", s.named);
    a("draw", s.draw);
    a("draws", s.draws);
    a("shape", s.shape);
    a("colours", s.colours);
  }
};

const json kLists = json::parse(R"({
  "xs": [1, 2.5, -3], "inners": [{"x": 1, "n": 2}, {"x": 3, "n": 4}], "counts": {"a": 1, "b": 2},
  "named": {"left": {"x": 0.5, "n": 1}}, "draw": {"distribution": "normal", "mean": 2, "sd": 0.5},
  "draws": [0.25, {"distribution": "uniform", "min": -1, "max": 1}], "shape": {"distribution": "uniform", "min": 2, "max": 3},
  "colours": ["red", "blue"]})");

std::string lists_error(const json& doc, Presence presence = Presence::optional) {
  Lists l;
  try {
    read_fields(doc, Where("f.json"), l, presence);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Fields, ReadsVectorsMapsAndVariantsFromHandWrittenJson) {
  Lists l;
  read_fields(kLists, Where("f.json"), l, Presence::required);
  EXPECT_EQ(l.xs, (std::vector<double>{1, 2.5, -3}));
  ASSERT_EQ(l.inners.size(), 2u);
  EXPECT_EQ(l.inners[1].x, 3);
  EXPECT_EQ(l.inners[1].n, 4);
  EXPECT_EQ(l.counts, (std::map<std::string, int>{{"a", 1}, {"b", 2}}));
  EXPECT_EQ(l.named.at("left").x, 0.5);
  ASSERT_TRUE(std::holds_alternative<Normal>(l.draw));
  EXPECT_EQ(std::get<Normal>(l.draw).mean, 2);
  EXPECT_EQ(std::get<Normal>(l.draw).sd, 0.5);
  ASSERT_EQ(l.draws.size(), 2u);
  EXPECT_EQ(std::get<double>(l.draws[0]), 0.25);  // a number is the plain alternative
  EXPECT_EQ(std::get<Uniform>(l.draws[1]).min, -1);
  ASSERT_TRUE(l.shape);
  EXPECT_EQ(std::get<Uniform>(*l.shape).max, 3);
  EXPECT_EQ(*l.colours, (std::vector<Colour>{Colour::red, Colour::blue}));
  // and writes them back as they were
  EXPECT_EQ(json::parse(to_json_fields(l).dump()), kLists);
}

TEST(Fields, AVariantKeepsTheBaseOfItsOwnAlternativeOnly) {
  Lists l;
  l.draw = Normal{5, 2};
  read_fields(json::parse(R"({"draw": {"distribution": "normal", "mean": 1}})"), Where("f.json"), l);
  EXPECT_EQ(std::get<Normal>(l.draw).sd, 2);  // the same alternative: a missing key keeps its value
  read_fields(json::parse(R"({"draw": {"distribution": "uniform", "max": 4}})"), Where("f.json"), l);
  EXPECT_EQ(std::get<Uniform>(l.draw).min, 0);  // another one starts from its defaults
  EXPECT_EQ(std::get<Uniform>(l.draw).max, 4);
}

TEST(Fields, ContainerAndVariantMessagesNameTheElement) {
  EXPECT_EQ(lists_error(json::parse(R"({"xs": 1})")), "f.json: xs: must be an array (got 1)");
  EXPECT_EQ(lists_error(json::parse(R"({"xs": [1, "a"]})")), "f.json: xs[1]: must be a number (got \"a\")");
  EXPECT_EQ(lists_error(json::parse(R"({"inners": [{"x": 1}, {"y": 2}]})")),
            "f.json: inners[1].y: unknown key (allowed: x, n) (got 2)");
  EXPECT_EQ(lists_error(json::parse(R"({"counts": [1]})")), "f.json: counts: must be an object (got [1])");
  EXPECT_EQ(lists_error(json::parse(R"({"counts": {"a": 1.5}})")), "f.json: counts.a: must be an integer (got 1.5)");
  EXPECT_EQ(lists_error(json::parse(R"({"draw": "x"})")),
            "f.json: draw: must be a number or an object with \"distribution\": uniform, normal (got \"x\")");
  EXPECT_EQ(lists_error(json::parse(R"({"shape": 1})")),
            "f.json: shape: must be an object with \"distribution\": uniform, normal (got 1)");
  EXPECT_EQ(lists_error(json::parse(R"({"draw": {"min": 1}})")),
            "f.json: draw.distribution: is required (valid: uniform, normal) (got nothing)");
  EXPECT_EQ(lists_error(json::parse(R"({"draw": {"distribution": "cauchy"}})")),
            "f.json: draw.distribution: unknown distribution (valid: uniform, normal) (got \"cauchy\")");
  EXPECT_EQ(lists_error(json::parse(R"({"draws": [{"distribution": "uniform", "mean": 1}]})")),
            "f.json: draws[0].mean: unknown key (allowed: distribution, min, max) (got 1)");
  EXPECT_EQ(lists_error(json::parse(R"({"draw": {"distribution": "normal"}})")),
            "f.json: draw.mean: is required (got nothing)");
  EXPECT_EQ(lists_error(json::parse(R"({"colours": ["red", "teal"]})")),
            "f.json: colours[1]: must be \"red\", \"green\" or \"blue\" (got \"teal\")");
  // a result file needs the containers too, and every key of each element
  json missing = kLists;
  missing.erase("counts");
  EXPECT_EQ(lists_error(missing, Presence::required), "f.json: counts: is required (got nothing)");
  missing = kLists;
  missing["draws"][1].erase("max");
  EXPECT_EQ(lists_error(missing, Presence::required), "f.json: draws[1].max: is required (got nothing)");
}

TEST(Fields, EnumTablesNameEveryValue) {
  EXPECT_STREQ(enum_name(Colour::red), "red");
  EXPECT_STREQ(enum_name(Colour::blue), "blue");
  EXPECT_EQ(enum_from_string<Colour>("green", Where("f")), Colour::green);
  EXPECT_EQ(enum_choices(Colour{}), "\"red\", \"green\" or \"blue\"");
}

}  // namespace
}  // namespace smctune

#include <gtest/gtest.h>

#include "depal/geometry/pose.hpp"
#include "depal/interfaces/error.hpp"
#include "depal/interfaces/json_fields.hpp"

namespace depal::io {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonFields, PoseRoundTripWithCanonicalSign) {
  const Iso3 T =
      make_pose(Vec3(1, -2, 3.5), Quat(Eigen::AngleAxisd(2.5, Vec3(1, 2, -1).normalized())));
  const auto j = pose_to_json(T);
  EXPECT_GE(j["quaternion_wxyz"][0].get<double>(), 0.0);
  const Iso3 back = pose_from_json(j, "f.json", "p");
  EXPECT_LT((back.matrix() - T.matrix()).norm(), 1e-12);
}

TEST(JsonFields, ReaderDefaultsAndTypedFields) {
  const auto j = parse_json(R"({"a": 2.5, "v": [1, 2, 3], "o": {"x": 1}})", "f.json");
  const JsonReader r(j, "f.json", "");
  EXPECT_EQ(r.number("a"), 2.5);
  EXPECT_EQ(r.number_or("b", 7.0), 7.0);
  EXPECT_EQ(r.vec3("v"), Vec3(1, 2, 3));
  EXPECT_EQ(r.vec2_or("w", Vec2(4, 5)), Vec2(4, 5));
  EXPECT_EQ(r.object("o").number("x"), 1.0);
  EXPECT_TRUE(r.pose_or("T", Iso3::Identity()).isApprox(Iso3::Identity()));
}

TEST(JsonFields, ErrorsNameFileLineAndField) {
  EXPECT_EQ(
      error_of([] { parse_json("{\n\"a\": 1,\n}", "f.json"); }).rfind("f.json:3: invalid JSON", 0),
      0u);
  const auto j = parse_json(
      R"({"a": "x", "v": [1, 2], "o": {"p": {"quaternion_wxyz": [0,0,0,0]}}, "n": -1})", "f.json");
  const JsonReader r(j, "f.json", "");
  EXPECT_EQ(error_of([&] { r.number("a"); }), "f.json: a: expected a finite number");
  EXPECT_EQ(error_of([&] { r.number("zz"); }), "f.json: zz: missing");
  EXPECT_EQ(error_of([&] { r.vec3("v"); }), "f.json: v: expected an array of 3 finite numbers");
  EXPECT_EQ(error_of([&] { r.positive_or("n", 1.0); }), "f.json: n: must be > 0");
  EXPECT_EQ(error_of([&] { r.object("o").pose_or("p", Iso3::Identity()); }),
            "f.json: o.p.quaternion_wxyz: zero or invalid quaternion");
  EXPECT_EQ(error_of([&] { r.only({"a", "v", "o"}); }), "f.json: n: unknown field");
  EXPECT_EQ(error_of([&] { r.object("a"); }), "f.json: a: expected a JSON object");
}

}  // namespace
}  // namespace depal::io

#include <gtest/gtest.h>

#include <random>

#include "depal/geometry/pose.hpp"
#include "depal/interfaces/robot_protocol.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io::robot {
namespace {

Command ok(std::string_view line) {
  auto r = parse_command(line);
  if (const auto* e = std::get_if<ParseError>(&r)) ADD_FAILURE() << line << ": " << e->message;
  return std::get<Command>(r);
}

ErrorCode err(std::string_view line) {
  auto r = parse_command(line);
  const auto* e = std::get_if<ParseError>(&r);
  if (!e) {
    ADD_FAILURE() << "'" << line << "' parsed";
    return ErrorCode::kInternal;
  }
  for (const char c : e->message) EXPECT_TRUE(c >= 0x20 && c <= 0x7e) << line;
  return e->code;
}

TEST(RobotProtocol, ParsesEveryCommand) {
  EXPECT_EQ(std::get<HelloCmd>(ok("HELLO s3cret")).token, "s3cret");
  EXPECT_EQ(std::get<HelloCmd>(ok("HELLO")).token, "");
  EXPECT_TRUE(std::holds_alternative<PickCmd>(ok("PICK")));
  EXPECT_TRUE(std::holds_alternative<StatusCmd>(ok("STATUS\r")));
  EXPECT_TRUE(std::holds_alternative<QuitCmd>(ok("  QUIT \t")));
  const auto r = std::get<ResultCmd>(ok("RESULT 42 OK -61.5"));
  EXPECT_EQ(r.id, 42u);
  EXPECT_TRUE(r.ok);
  ASSERT_TRUE(r.vacuum_kpa);
  EXPECT_DOUBLE_EQ(*r.vacuum_kpa, -61.5);
  const auto f = std::get<ResultCmd>(ok("RESULT\t9223372036854775807   FAIL"));
  EXPECT_EQ(f.id, 9223372036854775807ull);
  EXPECT_FALSE(f.ok);
  EXPECT_FALSE(f.vacuum_kpa);
}

TEST(RobotProtocol, RefusesMalformedLinesWithTheirCode) {
  EXPECT_EQ(err(""), ErrorCode::kSyntax);
  EXPECT_EQ(err(" \t "), ErrorCode::kSyntax);
  EXPECT_EQ(err("pick"), ErrorCode::kSyntax);  // command words are upper case
  EXPECT_EQ(err("PICK 1"), ErrorCode::kSyntax);
  EXPECT_EQ(err("STATUS now"), ErrorCode::kSyntax);
  EXPECT_EQ(err("HELLO a b"), ErrorCode::kSyntax);
  EXPECT_EQ(err("RESULT 1"), ErrorCode::kSyntax);
  EXPECT_EQ(err("RESULT 1 MAYBE"), ErrorCode::kSyntax);
  EXPECT_EQ(err("RESULT 1 OK 2 3"), ErrorCode::kSyntax);
  EXPECT_EQ(err("PICK\x01"), ErrorCode::kSyntax);
  EXPECT_EQ(err(std::string("PICK\0", 5)), ErrorCode::kSyntax);
  EXPECT_EQ(err("PICK \xc3\xa9"), ErrorCode::kSyntax);
  EXPECT_EQ(err("PICK\r\r"), ErrorCode::kSyntax);
  for (const char* id : {"0", "-1", "+1", "1.0", "1e3", "0x10", "9223372036854775808",
                         "99999999999999999999", "abc"})
    EXPECT_EQ(err(std::string("RESULT ") + id + " OK"), ErrorCode::kBadNumber) << id;
  for (const char* v : {"nan", "inf", "-inf", "1e400", "200.5", "-201", "12kPa", "+-5", "--5"})
    EXPECT_EQ(err(std::string("RESULT 1 OK ") + v), ErrorCode::kBadNumber) << v;
}

TEST(RobotProtocol, ErrorRepliesAreOneSafeLine) {
  EXPECT_EQ(format_error(ErrorCode::kUnknownId, "no pick 5"), "ERR 404 no pick 5\n");
  const std::string e = format_error(ErrorCode::kSyntax, "a\nb\rc\x7f" + std::string(500, 'x'));
  EXPECT_EQ(e.substr(0, 13), "ERR 400 a?b?c");
  EXPECT_EQ(e.find('\n'), e.size() - 1);
  EXPECT_LE(e.size(), 220u);
  const auto r = parse_command("FROB\x1b[2J");
  EXPECT_EQ(std::get<ParseError>(r).code, ErrorCode::kSyntax);
}

// Property: the wire pose read back with the KUKA convention is the pose sent, to the rounding
// (0.0005 mm, 0.0005 deg per field), for random rotations including near gimbal lock.
TEST(RobotProtocol, WirePoseRoundTripsThroughKukaAbc) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 2000; ++i) {
    Quat q(u(rng), u(rng), u(rng), u(rng));
    if (i % 10 == 0) q = Quat(Eigen::AngleAxisd(kPi / 2 * (i % 20 ? 1 : -1), Vec3::UnitY()));
    const Iso3 T = make_pose(Vec3(2000 * u(rng), 2000 * u(rng), 1500 * u(rng)), q);
    const std::string text = format_kuka_pose(to_wire_pose(T));
    const auto f = split(text, ' ');
    ASSERT_EQ(f.size(), 6u) << text;
    double v[6];
    for (int k = 0; k < 6; ++k) {
      const auto x = parse_double(f[static_cast<size_t>(k)]);
      ASSERT_TRUE(x) << text;
      EXPECT_NE(f[static_cast<size_t>(k)], "-0.000");
      v[k] = *x;
    }
    EXPECT_LT((Vec3(v[0], v[1], v[2]) - T.translation()).norm(), 1e-3) << text;
    EXPECT_GT(v[3], -180.0005);
    EXPECT_LT(v[3], 180.0005);
    EXPECT_LE(std::abs(v[4]), 90.0005);
    const Mat3 R = rotation_from_kuka({deg2rad(v[3]), deg2rad(v[4]), deg2rad(v[5])});
    EXPECT_LT(rad2deg(rotation_angle_between(R, T.linear())), 2e-3) << text;
  }
}

TEST(RobotProtocol, WirePoseOfAKnownPose) {
  // Tool pointing down (C = 180) and turned 30 deg about the base z axis.
  const Iso3 T = make_pose(Vec3(1200.25, -350.0, 812.0),
                           Quat(rotation_from_kuka({deg2rad(30.0), 0.0, deg2rad(180.0)})));
  EXPECT_EQ(format_kuka_pose(to_wire_pose(T)), "1200.250 -350.000 812.000 30.000 0.000 180.000");
}

}  // namespace
}  // namespace depal::io::robot

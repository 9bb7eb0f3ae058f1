#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <random>

#include "depal/geometry/pose.hpp"
#include "depal/interfaces/robot_session.hpp"
#include "depal/interfaces/text.hpp"
#include "support/fake_pick_service.hpp"
#include "support/temp_db.hpp"

namespace depal::io::robot {
namespace {

namespace fs = std::filesystem;

using test::TempDb;

// Parses `PICK <id> X Y Z A B C` into the id and the pose.
std::pair<std::uint64_t, Iso3> parse_pick(const std::string& reply) {
  const auto f = split(trim(reply), ' ');
  EXPECT_EQ(f.size(), 8u) << reply;
  EXPECT_EQ(f[0], "PICK") << reply;
  double v[6] = {};
  for (int i = 0; i < 6; ++i) v[i] = parse_double(f[static_cast<size_t>(i) + 2]).value_or(NAN);
  Iso3 T = Iso3::Identity();
  T.linear() = rotation_from_kuka({deg2rad(v[3]), deg2rad(v[4]), deg2rad(v[5])});
  T.translation() = Vec3(v[0], v[1], v[2]);
  return {static_cast<std::uint64_t>(parse_int(f[1]).value_or(0)), T};
}

void expect_same_pose(const Iso3& a, const Iso3& b) {
  EXPECT_LT((a.translation() - b.translation()).norm(), 1e-3);
  EXPECT_LT(rad2deg(rotation_angle_between(a.linear(), b.linear())), 2e-3);
}

TEST(RobotSession, UnloadsTheCellAndCounts) {
  test::FakePickService cell(6);
  PickDesk desk(cell, nullptr, "1.2.3");
  RobotSession s(desk, {});
  EXPECT_EQ(s.feed("HELLO\n"), "OK depal 1.2.3\n");
  int picks = 0;
  for (int step = 0; step < 20; ++step) {
    if (cell.left() == 0) break;
    const Iso3 expected = cell.front();
    const auto [id, T] = parse_pick(s.feed("PICK\n"));
    expect_same_pose(T, expected);
    EXPECT_EQ(desk.outstanding(), id);
    // The first box fails once (then is offered again).
    const bool ok = !(step == 0);
    EXPECT_EQ(s.feed("RESULT " + std::to_string(id) + (ok ? " OK 55.5\n" : " FAIL\n")), "OK\n");
    picks += ok;
  }
  EXPECT_EQ(picks, 6);
  EXPECT_EQ(s.feed("PICK\n"), "EMPTY\n");
  EXPECT_EQ(s.feed("PICK\n"), "EMPTY\n");
  EXPECT_EQ(s.feed("STATUS\n"), "STATUS picked=6 failed=1 interventions=0\n");
  EXPECT_EQ(s.feed("QUIT\nSTATUS\n"), "BYE\n");
  EXPECT_TRUE(s.closed());
  EXPECT_EQ(s.feed("STATUS\n"), "");
  EXPECT_EQ(cell.violations, 0);
  ASSERT_EQ(cell.vacuum_seen.size(), 7u);
  EXPECT_FALSE(cell.vacuum_seen[0]);
  EXPECT_DOUBLE_EQ(cell.vacuum_seen[1].value_or(0), 55.5);
}

TEST(RobotSession, RepeatedFailuresAskForAHuman) {
  test::FakePickService cell(1, 0);
  PickDesk desk(cell, nullptr, "v");
  RobotSession s(desk, {});
  const auto [id, T] = parse_pick(s.feed("PICK\n"));
  EXPECT_EQ(s.feed("RESULT " + std::to_string(id) + " FAIL 3\n"), "OK\n");
  EXPECT_EQ(s.feed("PICK\n"), "HUMAN box kept failing to lift\n");
  EXPECT_EQ(s.feed("STATUS\n"), "STATUS picked=0 failed=1 interventions=1\n");
  EXPECT_EQ(s.feed("PICK\n").substr(0, 7), "PICK 2 ");
}

TEST(RobotSession, TokenGuardsEverythingButHello) {
  test::FakePickService cell(3);
  PickDesk desk(cell, nullptr, "v");
  RobotSession s(desk, {"tok", 3});
  for (const char* line : {"PICK\n", "STATUS\n", "RESULT 1 OK\n", "QUIT\n", "garbage\n", "\n"})
    EXPECT_EQ(s.feed(line), "ERR 401 send HELLO <token> first\n") << line;
  EXPECT_FALSE(s.closed());
  EXPECT_EQ(s.feed("HELLO\n"), "ERR 403 wrong token\n");
  EXPECT_EQ(s.feed("HELLO tok2\n"), "ERR 403 wrong token\n");
  EXPECT_EQ(s.feed("HELLO tok\n"), "OK depal v\n");
  EXPECT_TRUE(s.authenticated());
  EXPECT_EQ(s.feed("HELLO tok\n").substr(0, 7), "ERR 409");
  EXPECT_EQ(s.feed("STATUS\n"), "STATUS picked=0 failed=0 interventions=0\n");
  EXPECT_EQ(cell.left(), 3u);  // nothing reached the cell before authentication

  RobotSession t(desk, {"tok", 3});
  EXPECT_EQ(t.feed("HELLO a\nHELLO b\nHELLO c\nHELLO tok\n"),
            "ERR 403 wrong token\nERR 403 wrong token\nERR 403 wrong token; closing\n");
  EXPECT_TRUE(t.closed());
  EXPECT_FALSE(t.authenticated());
}

TEST(RobotSession, OutOfOrderAndUnknownIdsAreRefusedAndChangeNothing) {
  test::FakePickService cell(3);
  PickDesk desk(cell, nullptr, "v");
  RobotSession s(desk, {});
  EXPECT_EQ(s.feed("RESULT 1 OK\n").substr(0, 8), "ERR 404 ");
  const auto [id, T] = parse_pick(s.feed("PICK\n"));
  EXPECT_EQ(id, 1u);
  EXPECT_EQ(s.feed("PICK\n"), "ERR 409 pick 1 is outstanding: send RESULT 1 first\n");
  EXPECT_EQ(s.feed("RESULT 2 OK\n").substr(0, 8), "ERR 404 ");
  EXPECT_EQ(s.feed("RESULT 1 MAYBE\n").substr(0, 8), "ERR 400 ");
  EXPECT_EQ(s.feed("RESULT 1 OK nan\n").substr(0, 8), "ERR 422 ");
  EXPECT_EQ(s.feed("RESULT 1 OK\n"), "OK\n");
  EXPECT_EQ(s.feed("RESULT 1 OK\n").substr(0, 8), "ERR 409 ");
  EXPECT_EQ(s.feed("STATUS\n"), "STATUS picked=1 failed=0 interventions=0\n");
  EXPECT_FALSE(s.closed());
  EXPECT_EQ(cell.violations, 0);
}

TEST(RobotSession, FramingDoesNotDependOnHowBytesArrive) {
  const std::string stream =
      "HELLO\r\nPICK\nRESULT 1 OK 10\nbad\n\nSTATUS\nPICK\nRESULT 2 FAIL\nPICK\nQUIT\nPICK\n";
  std::string whole;
  {
    test::FakePickService cell(4);
    PickDesk desk(cell, nullptr, "v");
    RobotSession s(desk, {});
    whole = s.feed(stream);
  }
  EXPECT_EQ(std::count(whole.begin(), whole.end(), '\n'), 10);
  EXPECT_EQ(whole.substr(whole.size() - 4), "BYE\n");
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    test::FakePickService cell(4);
    PickDesk desk(cell, nullptr, "v");
    RobotSession s(desk, {});
    std::string got;
    for (size_t i = 0; i < stream.size();) {
      const size_t n = std::uniform_int_distribution<size_t>(0, 7)(rng);
      got += s.feed(std::string_view(stream).substr(i, n));
      i += n;
    }
    EXPECT_EQ(got, whole);
  }
}

TEST(RobotSession, LineLengthLimit) {
  test::FakePickService cell(1);
  PickDesk desk(cell, nullptr, "v");
  RobotSession s(desk, {});
  // 1023 bytes + '\n' is a (bad) line; the connection stays.
  EXPECT_EQ(s.feed("STATUS" + std::string(1017, ' ') + "\n"),
            "STATUS picked=0 failed=0 interventions=0\n");
  EXPECT_EQ(s.feed(std::string(1023, 'x') + "\n").substr(0, 8), "ERR 400 ");
  EXPECT_FALSE(s.closed());
  // 1024 bytes without '\n' so far: refused and closed, even before the '\n' arrives.
  EXPECT_EQ(s.feed(std::string(1000, 'y')), "");
  EXPECT_EQ(s.feed(std::string(24, 'y')).substr(0, 8), "ERR 413 ");
  EXPECT_TRUE(s.closed());
  EXPECT_EQ(s.feed("\nSTATUS\n"), "");
}

TEST(RobotSession, SessionsShareTheCellButNotTheirState) {
  test::FakePickService cell(2);
  PickDesk desk(cell, nullptr, "v");
  RobotSession robot(desk, {"tok", 3});
  RobotSession intruder(desk, {"tok", 3});
  EXPECT_EQ(robot.feed("HELLO tok\n"), "OK depal v\n");
  EXPECT_EQ(intruder.feed(std::string(1030, 'z')).substr(0, 8), "ERR 413 ");
  const auto [id, T] = parse_pick(robot.feed("PICK\n"));
  EXPECT_NE(robot.id(), intruder.id());
  // A reconnected robot (a new session) may report the outstanding pick.
  RobotSession again(desk, {"tok", 3});
  EXPECT_EQ(again.feed("RESULT 1 OK\n").substr(0, 8), "ERR 401 ");
  EXPECT_EQ(again.feed("HELLO tok\nRESULT " + std::to_string(id) + " OK\n"), "OK depal v\nOK\n");
  EXPECT_EQ(robot.feed("STATUS\n"), "STATUS picked=1 failed=0 interventions=0\n");
}

TEST(RobotSession, InvalidPoseFromTheCellIsNeverSent) {
  class BadCell : public test::FakePickService {
   public:
    BadCell() : FakePickService(1) {}
    cell::NextPick next_pick() override {
      auto n = FakePickService::next_pick();
      if (auto* g = std::get_if<cell::Grasp>(&n); g && calls++ == 0)
        g->T_base_tool.linear()(0, 1) = 0.5;
      return n;
    }
    int calls = 0;
  } cell;
  PickDesk desk(cell, nullptr, "v");
  RobotSession s(desk, {});
  EXPECT_EQ(s.feed("PICK\n"), "ERR 500 cell returned an invalid grasp pose (not sent)\n");
  EXPECT_FALSE(desk.outstanding());
  EXPECT_EQ(s.feed("PICK\n").substr(0, 7), "PICK 1 ");
  EXPECT_EQ(cell.violations, 0);
}

TEST(RobotSession, EveryAcknowledgementIsLoggedBeforeTheReplyAndARestartResumes) {
  TempDb db("session_resume");
  std::uint64_t open_id = 0;
  {
    PickLog log(db.path.string());
    test::FakePickService cell(5);
    PickDesk desk(cell, &log, "v");
    RobotSession s(desk, {});
    for (int i = 0; i < 2; ++i) {
      const auto [id, T] = parse_pick(s.feed("PICK\n"));
      auto records = log.read_all();
      ASSERT_EQ(records.back().kind, LogKind::kPick);
      EXPECT_EQ(records.back().pick_id, id);
      const std::string pose = format_kuka_pose(*records.back().pose);
      expect_same_pose(parse_pick("PICK 1 " + pose).second, T);
      EXPECT_EQ(s.feed("RESULT " + std::to_string(id) + (i == 0 ? " OK 60\n" : " FAIL\n")), "OK\n");
      records = log.read_all();
      EXPECT_EQ(records.back().kind, LogKind::kResult);
      EXPECT_EQ(records.back().ok, i == 0);
    }
    const size_t before = log.read_all().size();
    EXPECT_EQ(s.feed("bogus\n").substr(0, 8), "ERR 400 ");  // no command: not logged
    EXPECT_EQ(s.feed("RESULT 77 OK\n").substr(0, 8), "ERR 404 ");
    const auto records = log.read_all();
    ASSERT_EQ(records.size(), before + 1);
    EXPECT_EQ(records.back().kind, LogKind::kRefusal);
    EXPECT_EQ(records.back().code, 404);
    open_id = parse_pick(s.feed("PICK\n")).first;  // never reported: the "robot" dies
  }
  PickLog log(db.path.string());
  test::FakePickService cell(5);
  PickDesk desk(cell, &log, "v");
  RobotSession s(desk, {});
  EXPECT_EQ(s.feed("STATUS\n"), "STATUS picked=1 failed=1 interventions=0\n");
  EXPECT_EQ(s.feed("RESULT " + std::to_string(open_id) + " OK\n").substr(0, 8), "ERR 409 ");
  EXPECT_EQ(parse_pick(s.feed("PICK\n")).first, open_id + 1);
  int abandoned = 0;
  for (const auto& r : log.read_all())
    abandoned += r.kind == LogKind::kAbandon && r.pick_id == open_id;
  EXPECT_EQ(abandoned, 1);
}

TEST(RobotSession, WhenTheLogCannotStoreNothingIsAcknowledged) {
  TempDb db("session_busy");
  PickLog log(db.path.string());
  test::FakePickService cell(2);
  PickDesk desk(cell, &log, "v");
  RobotSession s(desk, {});
  // Another connection holds the write lock: appends fail after the busy time-out.
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(db.path.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_EQ(s.feed("PICK\n"), "ERR 500 pick log failed; nothing was acknowledged\n");
  EXPECT_FALSE(desk.outstanding());
  ASSERT_EQ(sqlite3_exec(other, "COMMIT", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(other);
  const Iso3 first = cell.front();
  const auto [id, T] = parse_pick(s.feed("PICK\n"));  // the same grasp, now acknowledged
  EXPECT_EQ(id, 1u);
  expect_same_pose(T, first);
  EXPECT_EQ(cell.violations, 0);
}

}  // namespace
}  // namespace depal::io::robot

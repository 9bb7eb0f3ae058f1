#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/pick_log.hpp"
#include "support/temp_db.hpp"

namespace depal::io {
namespace {

namespace fs = std::filesystem;

using test::TempDb;

std::string pragma(const fs::path& path, const char* sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  std::string value;
  sqlite3_exec(
      db, sql,
      [](void* out, int, char** v, char**) {
        *static_cast<std::string*>(out) = v[0] ? v[0] : "";
        return 0;
      },
      &value, nullptr);
  sqlite3_close(db);
  return value;
}

TEST(PickLog, RecordsRoundTripWithEveryField) {
  TempDb db("picklog_roundtrip");
  {
    PickLog log(db.path.string());
    LogRecord pick;
    pick.kind = LogKind::kPick;
    pick.session = 3;
    pick.pick_id = 9223372036854775807ull;
    pick.pose = std::array<double, 6>{1.5, -2.25, 3e3, 179.999, -90.0, 0.001};
    log.append(pick);
    EXPECT_EQ(pick.seq, 1);
    EXPECT_GT(pick.time_ms, 1700000000000);
    LogRecord result;
    result.kind = LogKind::kResult;
    result.pick_id = 5;
    result.ok = false;
    result.vacuum_kpa = -12.5;
    log.append(result);
    LogRecord refusal;
    refusal.kind = LogKind::kRefusal;
    refusal.code = 413;
    refusal.text = "line 'x' too long";
    log.append(refusal);
  }
  PickLog log(db.path.string(), false);
  const auto r = log.read_all();
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].kind, LogKind::kPick);
  EXPECT_EQ(r[0].session, 3);
  EXPECT_EQ(r[0].pick_id, 9223372036854775807ull);
  ASSERT_TRUE(r[0].pose);
  EXPECT_EQ((*r[0].pose)[2], 3e3);
  EXPECT_EQ((*r[0].pose)[5], 0.001);
  EXPECT_FALSE(r[0].ok);
  EXPECT_FALSE(r[0].vacuum_kpa);
  EXPECT_EQ(r[1].ok, false);
  EXPECT_EQ(r[1].vacuum_kpa, -12.5);
  EXPECT_FALSE(r[1].pose);
  EXPECT_EQ(r[2].code, 413);
  EXPECT_EQ(r[2].text, "line 'x' too long");
  EXPECT_FALSE(r[2].pick_id);
  EXPECT_EQ(to_string(r[2].kind), "refusal");
  // The durability settings the server relies on.
  EXPECT_EQ(pragma(db.path, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(pragma(db.path, "PRAGMA user_version"), "1");
}

TEST(PickLog, ResumeCountsResultsInterventionsAndOpenPicks) {
  TempDb db("picklog_resume");
  PickLog log(db.path.string());
  const auto add = [&](LogKind kind, std::optional<std::uint64_t> id, std::optional<bool> ok) {
    LogRecord r;
    r.kind = kind;
    r.pick_id = id;
    r.ok = ok;
    log.append(r);
  };
  add(LogKind::kStart, {}, {});
  add(LogKind::kPick, 1, {});
  add(LogKind::kResult, 1, true);
  add(LogKind::kPick, 2, {});
  add(LogKind::kResult, 2, false);
  add(LogKind::kHuman, {}, {});
  add(LogKind::kPick, 3, {});
  add(LogKind::kAbandon, 3, {});
  add(LogKind::kPick, 4, {});
  add(LogKind::kRefusal, {}, {});
  const LogResume res = log.resume();
  EXPECT_EQ(res.last_pick_id, 4u);
  EXPECT_EQ(res.counters.picked, 1u);
  EXPECT_EQ(res.counters.failed, 1u);
  EXPECT_EQ(res.counters.interventions, 1u);
  EXPECT_EQ(res.unreported, std::vector<std::uint64_t>{4});
}

TEST(PickLog, RefusesFilesThatAreNotPickLogs) {
  TempDb db("picklog_foreign");
  EXPECT_THROW(PickLog(db.path.string(), false), InputError);  // missing, not created
  EXPECT_FALSE(fs::exists(db.path));
  pragma(db.path, "CREATE TABLE t (x)");
  EXPECT_THROW(PickLog(db.path.string()), InputError);
  db.clear();
  pragma(db.path, "PRAGMA user_version=7");
  pragma(db.path, "CREATE TABLE events (x)");
  try {
    PickLog log(db.path.string());
    ADD_FAILURE() << "opened a newer schema";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos) << e.what();
  }
  db.clear();
  std::ofstream(db.path) << "this is not sqlite at all, just text that is long enough to matter\n";
  EXPECT_ANY_THROW(PickLog(db.path.string()));
}

}  // namespace
}  // namespace depal::io

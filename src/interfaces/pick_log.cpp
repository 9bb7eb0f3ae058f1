#include "depal/interfaces/pick_log.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "depal/interfaces/error.hpp"

namespace depal::io {

namespace {

constexpr int kSchemaVersion = 1;

constexpr const char* kKindNames[] = {"start",  "pick",    "empty",  "human",
                                      "result", "refusal", "abandon"};

LogKind kind_from_string(const std::string& s, const std::string& path) {
  for (int i = 0; i < 7; ++i)
    if (s == kKindNames[i]) return static_cast<LogKind>(i);
  throw InputError(path, 0, "unknown record kind '" + s + "' in table events");
}

class Statement {
 public:
  Statement(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK)
      throw std::runtime_error(std::string("pick log: ") + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  sqlite3_stmt* get() { return stmt_; }
  /// SQLITE_ROW or SQLITE_DONE; throws on anything else.
  int step() {
    const int rc = sqlite3_step(stmt_);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
      throw std::runtime_error(std::string("pick log: ") + sqlite3_errmsg(db_));
    return rc;
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

void exec(sqlite3* db, const char* sql) {
  char* msg = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &msg) != SQLITE_OK) {
    const std::string what = msg ? msg : sqlite3_errmsg(db);
    sqlite3_free(msg);
    throw std::runtime_error("pick log: " + what);
  }
}

std::int64_t now_ms() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

template <class T>
void bind_optional(sqlite3_stmt* s, int index, const std::optional<T>& v) {
  if (!v)
    sqlite3_bind_null(s, index);
  else if constexpr (std::is_floating_point_v<T>)
    sqlite3_bind_double(s, index, *v);
  else
    sqlite3_bind_int64(s, index, static_cast<sqlite3_int64>(*v));
}

bool is_null(sqlite3_stmt* s, int col) {
  return sqlite3_column_type(s, col) == SQLITE_NULL;
}

}  // namespace

std::string to_string(LogKind kind) {
  return kKindNames[static_cast<int>(kind)];
}

PickLog::PickLog(const std::string& path, bool create) : path_(path) {
  if (!create && !std::filesystem::exists(path)) throw InputError(path, 0, "no such pick log");
  const int flags = SQLITE_OPEN_READWRITE | (create ? SQLITE_OPEN_CREATE : 0);
  if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    const std::string what = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw std::runtime_error("cannot open pick log " + path + ": " + what);
  }
  try {
    sqlite3_busy_timeout(db_, 1000);
    int version = 0;
    {
      Statement s(db_, "PRAGMA user_version");
      if (s.step() == SQLITE_ROW) version = sqlite3_column_int(s.get(), 0);
    }
    if (version > kSchemaVersion)
      throw InputError(path, 0,
                       "pick log schema " + std::to_string(version) + " is newer than " +
                           std::to_string(kSchemaVersion));
    if (version == 0) {
      Statement s(db_, "SELECT count(*) FROM sqlite_master");
      s.step();
      if (sqlite3_column_int(s.get(), 0) != 0)
        throw InputError(path, 0, "not a depal pick log (it has other tables)");
      if (!create) throw InputError(path, 0, "not a depal pick log (no events table)");
    }
    exec(db_, "PRAGMA journal_mode=WAL");
    exec(db_, "PRAGMA synchronous=FULL");
    if (version == 0)
      exec(db_,
           "BEGIN IMMEDIATE;"
           "CREATE TABLE events (seq INTEGER PRIMARY KEY, time_ms INTEGER NOT NULL,"
           " kind TEXT NOT NULL, session INTEGER NOT NULL, pick_id INTEGER,"
           " x_mm REAL, y_mm REAL, z_mm REAL, a_deg REAL, b_deg REAL, c_deg REAL,"
           " ok INTEGER, vacuum_kpa REAL, code INTEGER NOT NULL, text TEXT NOT NULL);"
           "PRAGMA user_version=1;"
           "COMMIT");
  } catch (const InputError&) {
    sqlite3_close(db_);
    throw;
  } catch (const std::exception& e) {  // e.g. "file is not a database"
    sqlite3_close(db_);
    throw InputError(path, 0, e.what());
  }
}

PickLog::~PickLog() {
  sqlite3_close(db_);
}

void PickLog::append(LogRecord& r) {
  Statement s(db_,
              "INSERT INTO events (time_ms, kind, session, pick_id, x_mm, y_mm, z_mm, a_deg, "
              "b_deg, c_deg, ok, vacuum_kpa, code, text) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
  const std::int64_t t = now_ms();
  sqlite3_stmt* st = s.get();
  const std::string kind = to_string(r.kind);
  sqlite3_bind_int64(st, 1, t);
  sqlite3_bind_text(st, 2, kind.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(st, 3, r.session);
  bind_optional(st, 4, r.pick_id);
  for (int i = 0; i < 6; ++i)
    bind_optional(st, 5 + i,
                  r.pose ? std::optional<double>((*r.pose)[static_cast<size_t>(i)]) : std::nullopt);
  bind_optional(st, 11, r.ok ? std::optional<int>(*r.ok ? 1 : 0) : std::nullopt);
  bind_optional(st, 12, r.vacuum_kpa);
  sqlite3_bind_int(st, 13, r.code);
  sqlite3_bind_text(st, 14, r.text.c_str(), static_cast<int>(r.text.size()), SQLITE_TRANSIENT);
  // Autocommit: the INSERT is one transaction, synced (synchronous=FULL) before step() returns.
  s.step();
  r.seq = sqlite3_last_insert_rowid(db_);
  r.time_ms = t;
}

std::vector<LogRecord> PickLog::read_all() const {
  Statement s(db_,
              "SELECT seq, time_ms, kind, session, pick_id, x_mm, y_mm, z_mm, a_deg, b_deg, "
              "c_deg, ok, vacuum_kpa, code, text FROM events ORDER BY seq");
  std::vector<LogRecord> out;
  sqlite3_stmt* st = s.get();
  while (s.step() == SQLITE_ROW) {
    LogRecord r;
    r.seq = sqlite3_column_int64(st, 0);
    r.time_ms = sqlite3_column_int64(st, 1);
    const auto* kind = reinterpret_cast<const char*>(sqlite3_column_text(st, 2));
    r.kind = kind_from_string(kind ? kind : "", path_);
    r.session = sqlite3_column_int64(st, 3);
    if (!is_null(st, 4)) r.pick_id = static_cast<std::uint64_t>(sqlite3_column_int64(st, 4));
    if (!is_null(st, 5)) {
      std::array<double, 6> p{};
      for (int i = 0; i < 6; ++i) p[static_cast<size_t>(i)] = sqlite3_column_double(st, 5 + i);
      r.pose = p;
    }
    if (!is_null(st, 11)) r.ok = sqlite3_column_int(st, 11) != 0;
    if (!is_null(st, 12)) r.vacuum_kpa = sqlite3_column_double(st, 12);
    r.code = sqlite3_column_int(st, 13);
    const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(st, 14));
    r.text = text ? text : "";
    out.push_back(std::move(r));
  }
  return out;
}

LogResume PickLog::resume() const {
  LogResume res;
  std::set<std::uint64_t> open;
  for (const LogRecord& r : read_all()) {
    if (r.pick_id) res.last_pick_id = std::max(res.last_pick_id, *r.pick_id);
    switch (r.kind) {
      case LogKind::kPick:
        if (r.pick_id) open.insert(*r.pick_id);
        break;
      case LogKind::kResult:
        if (r.pick_id) open.erase(*r.pick_id);
        ++(r.ok.value_or(false) ? res.counters.picked : res.counters.failed);
        break;
      case LogKind::kAbandon:
        if (r.pick_id) open.erase(*r.pick_id);
        break;
      case LogKind::kHuman:
        ++res.counters.interventions;
        break;
      default:
        break;
    }
  }
  res.unreported.assign(open.begin(), open.end());
  return res;
}

}  // namespace depal::io

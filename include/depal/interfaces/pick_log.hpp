#pragma once
// The pick log of `depal serve --db`: an append-only SQLite journal of everything the server
// acknowledged to a robot (picks handed out, results, empty and human-intervention answers,
// refusals). Each record is its own transaction in WAL mode with synchronous=FULL and is durable
// when append() returns, so a reply is only sent after its record is on disk: a kill -9 of the
// server loses no acknowledged record.
//
// Table `events` (schema version 1, PRAGMA user_version = 1):
//   seq INTEGER PRIMARY KEY, time_ms INTEGER (Unix time, ms), kind TEXT, session INTEGER,
//   pick_id INTEGER, x_mm, y_mm, z_mm, a_deg, b_deg, c_deg REAL (the pose as sent),
//   ok INTEGER (0/1), vacuum_kpa REAL, code INTEGER (ERR code), text TEXT.
// Absent values are NULL.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "depal/cell/pick_service.hpp"

struct sqlite3;

namespace depal::io {

enum class LogKind {
  kStart,    ///< the server started (text: version); session 0
  kPick,     ///< PICK answered with a grasp: pick_id, pose
  kEmpty,    ///< PICK answered EMPTY
  kHuman,    ///< PICK answered HUMAN: text = reason
  kResult,   ///< RESULT accepted: pick_id, ok, vacuum_kpa
  kRefusal,  ///< an ERR reply: code, text = message
  kAbandon,  ///< at start: a pick of an earlier run that never got a RESULT (pick_id)
};

std::string to_string(LogKind kind);

struct LogRecord {
  std::int64_t seq = 0;      ///< assigned by append()
  std::int64_t time_ms = 0;  ///< assigned by append() (Unix time in ms)
  LogKind kind = LogKind::kStart;
  std::int64_t session = 0;  ///< connection number of this server run; 0 = the server itself
  std::optional<std::uint64_t> pick_id;
  std::optional<std::array<double, 6>> pose;  ///< X Y Z (mm) A B C (deg), as sent on the wire
  std::optional<bool> ok;
  std::optional<double> vacuum_kpa;
  int code = 0;  ///< ERR code of a refusal, else 0
  std::string text;
};

/// What a restart continues from.
struct LogResume {
  std::uint64_t last_pick_id = 0;         ///< highest pick id handed out (0 = none)
  cell::PickCounters counters;            ///< results OK / FAIL and HUMAN answers so far
  std::vector<std::uint64_t> unreported;  ///< picks without a RESULT (and not yet abandoned)
};

class PickLog {
 public:
  /// Opens the log; with create, a missing or empty file becomes a new log. Throws InputError when
  /// the file is missing (without create) or is not a depal pick log (or has a newer schema),
  /// std::runtime_error when SQLite cannot open it.
  explicit PickLog(const std::string& path, bool create = true);
  ~PickLog();
  PickLog(const PickLog&) = delete;
  PickLog& operator=(const PickLog&) = delete;

  /// Stores one record in its own transaction; fills seq and time_ms. Throws std::runtime_error
  /// when it is not stored (then nothing of it is).
  void append(LogRecord& record);

  std::vector<LogRecord> read_all() const;
  LogResume resume() const;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

}  // namespace depal::io

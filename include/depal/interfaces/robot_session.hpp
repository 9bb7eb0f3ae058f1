#pragma once
// The state machine behind `depal serve`, free of sockets so that it can be tested and fuzzed by
// feeding bytes and reading replies.
//
// PickDesk is the one shared state of a server: the cell (PickService), the pick outstanding at
// the robot, the ids and the pick log. RobotSession is one connection: it frames the byte stream
// into lines, enforces authentication and answers each line through the desk. Every reply that
// acknowledges something (PICK, EMPTY, HUMAN, RESULT's OK) and every refusal of a command (ERR
// 403, 404, 408, 409, 413, 500, 503) is stored in the pick log, when there is one, before the reply
// is returned; when the log cannot store an acknowledgement, the reply is `ERR 500` and nothing is
// acknowledged (a grasp that could not be logged is kept and handed out by the next PICK). Lines
// that are no command at all (ERR 400, 422, and 401 before authentication) are only answered.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "depal/cell/pick_service.hpp"
#include "depal/interfaces/pick_log.hpp"
#include "depal/interfaces/robot_protocol.hpp"

namespace depal::io::robot {

class PickDesk {
 public:
  /// `log` may be null (no pick log). With a log, ids and counters continue from it; picks of an
  /// earlier run that never got a RESULT are recorded as abandoned (their RESULT is refused with
  /// kOutOfOrder), and a start record is written. Throws std::runtime_error if that fails.
  PickDesk(cell::PickService& service, PickLog* log, std::string version);

  const std::string& version() const { return version_; }

  /// A new connection number (1, 2, ...) for the log.
  std::int64_t open_session() { return ++sessions_; }

  /// The replies, each one line with its '\n'.
  std::string pick(std::int64_t session);
  std::string result(std::int64_t session, const ResultCmd& cmd);
  std::string status() const;
  /// `ERR <code> <message>`, logged as a refusal.
  std::string refuse(std::int64_t session, ErrorCode code, std::string_view message);

  /// Counters of earlier runs (from the log) plus the service's own.
  cell::PickCounters counters() const;
  /// The pick id the robot holds, if any.
  std::optional<std::uint64_t> outstanding() const;

 private:
  struct Outstanding {
    std::uint64_t id;          ///< wire id
    std::uint64_t service_id;  ///< the service's id of the grasp
  };

  /// Appends when there is a log; false (and nothing appended) when the log failed.
  bool record(LogRecord r);

  cell::PickService& service_;
  PickLog* log_;
  std::string version_;
  cell::PickCounters earlier_;
  std::uint64_t last_id_ = 0;
  std::int64_t sessions_ = 0;
  std::optional<Outstanding> outstanding_;
  std::optional<cell::Grasp> unsent_;  ///< a grasp from the service whose log record failed
};

struct SessionConfig {
  std::string token;       ///< empty: no authentication (HELLO optional)
  int max_bad_tokens = 3;  ///< wrong HELLOs in a row before the connection is closed
};

class RobotSession {
 public:
  RobotSession(PickDesk& desk, SessionConfig config);

  /// Feeds received bytes (any split of the stream); returns the replies to send, in order.
  /// After closed() is true, further bytes are ignored and nothing more is returned.
  std::string feed(std::string_view bytes);

  /// The reply to send when the connection was idle too long; closes the session.
  std::string idle_timeout();

  /// True once the connection must be closed after the last replies were sent (QUIT, a line too
  /// long, too many bad tokens, idle time-out).
  bool closed() const { return closed_; }
  bool authenticated() const { return authenticated_; }
  std::int64_t id() const { return id_; }

 private:
  std::string handle_line(std::string_view line);
  std::string hello(const HelloCmd& cmd);

  PickDesk& desk_;
  SessionConfig config_;
  std::int64_t id_;
  std::string partial_;  ///< bytes of the line being received (without '\n')
  bool authenticated_;
  bool hello_seen_ = false;
  int bad_tokens_ = 0;
  bool closed_ = false;
};

}  // namespace depal::io::robot

#include "depal/interfaces/robot_session.hpp"

#include <cmath>
#include <exception>

namespace depal::io::robot {

namespace {

// A pose goes to a robot only when it is finite and its rotation is a proper rotation.
bool is_sendable(const Iso3& T) {
  const Mat3 R = T.linear();
  if (!T.translation().allFinite() || !R.allFinite()) return false;
  return (R.transpose() * R - Mat3::Identity()).norm() < 1e-6 && R.determinant() > 0.0;
}

// Compares without an early exit so that the time does not tell how much of a token was right.
bool same_token(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace

PickDesk::PickDesk(cell::PickService& service, PickLog* log, std::string version)
    : service_(service), log_(log), version_(std::move(version)) {
  if (!log_) return;
  const LogResume res = log_->resume();
  earlier_ = res.counters;
  last_id_ = res.last_pick_id;
  for (const std::uint64_t id : res.unreported) {
    LogRecord r;
    r.kind = LogKind::kAbandon;
    r.pick_id = id;
    r.text = "no RESULT before the server stopped";
    log_->append(r);
  }
  LogRecord start;
  start.kind = LogKind::kStart;
  start.text = "depal " + version_;
  log_->append(start);
}

bool PickDesk::record(LogRecord r) {
  if (!log_) return true;
  try {
    log_->append(r);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::string PickDesk::refuse(std::int64_t session, ErrorCode code, std::string_view message) {
  LogRecord r;
  r.kind = LogKind::kRefusal;
  r.session = session;
  r.code = static_cast<int>(code);
  r.text = sanitize_text(message);
  record(r);  // a refusal acknowledges nothing, so it is answered even when the log failed
  return format_error(code, message);
}

std::string PickDesk::pick(std::int64_t session) {
  if (outstanding_) {
    const std::string id = std::to_string(outstanding_->id);
    return refuse(session, ErrorCode::kOutOfOrder,
                  "pick " + id + " is outstanding: send RESULT " + id + " first");
  }
  const std::string log_failed = "pick log failed; nothing was acknowledged";
  if (!unsent_) {
    cell::NextPick next;
    try {
      next = service_.next_pick();
    } catch (const std::exception& e) {
      return refuse(session, ErrorCode::kInternal, std::string("cell failed: ") + e.what());
    }
    if (std::holds_alternative<cell::PalletEmpty>(next)) {
      LogRecord r;
      r.kind = LogKind::kEmpty;
      r.session = session;
      return record(r) ? "EMPTY\n" : refuse(session, ErrorCode::kInternal, log_failed);
    }
    if (const auto* human = std::get_if<cell::HumanIntervention>(&next)) {
      LogRecord r;
      r.kind = LogKind::kHuman;
      r.session = session;
      r.text = sanitize_text(human->reason.empty() ? "no reason given" : human->reason);
      return record(r) ? "HUMAN " + r.text + "\n"
                       : refuse(session, ErrorCode::kInternal, log_failed);
    }
    unsent_ = std::get<cell::Grasp>(next);
  }
  if (!is_sendable(unsent_->T_base_tool)) {
    // A contract violation of the cell: never send it; tell the cell it was not performed.
    const std::uint64_t service_id = unsent_->id;
    unsent_.reset();
    service_.report_result(service_id, false, std::nullopt);
    return refuse(session, ErrorCode::kInternal, "cell returned an invalid grasp pose (not sent)");
  }
  LogRecord r;
  r.kind = LogKind::kPick;
  r.session = session;
  r.pick_id = last_id_ + 1;
  r.pose = to_wire_pose(unsent_->T_base_tool);
  if (!record(r)) return refuse(session, ErrorCode::kInternal, log_failed);
  last_id_ = *r.pick_id;
  outstanding_ = Outstanding{last_id_, unsent_->id};
  const std::string reply =
      "PICK " + std::to_string(last_id_) + " " + format_kuka_pose(*r.pose) + "\n";
  unsent_.reset();
  return reply;
}

std::string PickDesk::result(std::int64_t session, const ResultCmd& cmd) {
  const std::string id = std::to_string(cmd.id);
  if (cmd.id > last_id_)
    return refuse(session, ErrorCode::kUnknownId, "no pick " + id + " was handed out");
  if (!outstanding_ || outstanding_->id != cmd.id) {
    const std::string now =
        outstanding_ ? "; pick " + std::to_string(outstanding_->id) + " is" : "; none is";
    return refuse(session, ErrorCode::kOutOfOrder,
                  "pick " + id + " is not outstanding (reported or abandoned)" + now);
  }
  LogRecord r;
  r.kind = LogKind::kResult;
  r.session = session;
  r.pick_id = cmd.id;
  r.ok = cmd.ok;
  r.vacuum_kpa = cmd.vacuum_kpa;
  if (!record(r))
    return refuse(session, ErrorCode::kInternal, "pick log failed; the result was not accepted");
  const std::uint64_t service_id = outstanding_->service_id;
  outstanding_.reset();
  try {
    service_.report_result(service_id, cmd.ok, cmd.vacuum_kpa);
  } catch (const std::exception& e) {
    return refuse(session, ErrorCode::kInternal,
                  std::string("result stored, but the cell failed: ") + e.what());
  }
  return "OK\n";
}

cell::PickCounters PickDesk::counters() const {
  const cell::PickCounters now = service_.status();
  return {earlier_.picked + now.picked, earlier_.failed + now.failed,
          earlier_.interventions + now.interventions};
}

std::string PickDesk::status() const {
  const cell::PickCounters c = counters();
  return "STATUS picked=" + std::to_string(c.picked) + " failed=" + std::to_string(c.failed) +
         " interventions=" + std::to_string(c.interventions) + "\n";
}

std::optional<std::uint64_t> PickDesk::outstanding() const {
  if (!outstanding_) return std::nullopt;
  return outstanding_->id;
}

RobotSession::RobotSession(PickDesk& desk, SessionConfig config)
    : desk_(desk),
      config_(std::move(config)),
      id_(desk.open_session()),
      authenticated_(config_.token.empty()) {}

std::string RobotSession::feed(std::string_view bytes) {
  std::string out;
  while (!closed_ && !bytes.empty()) {
    const size_t nl = bytes.find('\n');
    const std::string_view piece = bytes.substr(0, nl);
    if (partial_.size() + piece.size() > kMaxLineBytes - 1) {
      out += desk_.refuse(id_, ErrorCode::kLineTooLong,
                          "line longer than " + std::to_string(kMaxLineBytes) + " bytes");
      closed_ = true;
      break;
    }
    if (nl == std::string_view::npos) {
      partial_.append(piece);
      break;
    }
    if (partial_.empty()) {
      out += handle_line(piece);
    } else {
      partial_.append(piece);
      const std::string line = std::move(partial_);
      partial_.clear();
      out += handle_line(line);
    }
    bytes.remove_prefix(nl + 1);
  }
  return out;
}

std::string RobotSession::idle_timeout() {
  if (closed_) return {};
  closed_ = true;
  return desk_.refuse(id_, ErrorCode::kIdleTimeout, "idle too long; closing");
}

std::string RobotSession::hello(const HelloCmd& cmd) {
  if (hello_seen_) return desk_.refuse(id_, ErrorCode::kOutOfOrder, "HELLO was already accepted");
  if (!config_.token.empty() && !same_token(cmd.token, config_.token)) {
    if (++bad_tokens_ >= config_.max_bad_tokens) closed_ = true;
    return desk_.refuse(id_, ErrorCode::kBadToken,
                        closed_ ? "wrong token; closing" : "wrong token");
  }
  hello_seen_ = true;
  authenticated_ = true;
  bad_tokens_ = 0;
  return "OK depal " + desk_.version() + "\n";
}

std::string RobotSession::handle_line(std::string_view line) {
  const auto parsed = parse_command(line);
  const Command* cmd = std::get_if<Command>(&parsed);
  if (!authenticated_) {
    // Before authentication only HELLO is answered; nothing tells what else would be valid.
    if (cmd && std::holds_alternative<HelloCmd>(*cmd)) return hello(std::get<HelloCmd>(*cmd));
    return format_error(ErrorCode::kNotAuthenticated, "send HELLO <token> first");
  }
  // Lines that are not commands are answered but not logged: a flood of them must not stall the
  // server with a disk sync per line.
  if (!cmd) {
    const ParseError& e = std::get<ParseError>(parsed);
    return format_error(e.code, e.message);
  }
  if (const auto* h = std::get_if<HelloCmd>(cmd)) return hello(*h);
  if (std::holds_alternative<PickCmd>(*cmd)) return desk_.pick(id_);
  if (const auto* r = std::get_if<ResultCmd>(cmd)) return desk_.result(id_, *r);
  if (std::holds_alternative<StatusCmd>(*cmd)) return desk_.status();
  closed_ = true;  // QUIT
  return "BYE\n";
}

}  // namespace depal::io::robot

#pragma once
// The robot-controller line protocol of `depal serve` (docs/server.md): parsing of one request line
// and formatting of replies. Pure functions, no I/O.
//
// Requests are ASCII lines of at most kMaxLineBytes bytes including the terminating '\n' (a '\r'
// before it is tolerated); fields are separated by one or more spaces or tabs; command words are
// upper case. Poses on the wire are the tool pose in the robot base frame as KUKA writes it:
// X Y Z in mm, A B C in degrees (A about z, B about y, C about x, R = Rz(A) Ry(B) Rx(C)).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "depal/geometry/types.hpp"

namespace depal::io::robot {

/// Longest request line, '\n' included; a longer one is answered with kLineTooLong and closed.
inline constexpr std::size_t kMaxLineBytes = 1024;
/// Vacuum readings outside [-kMaxVacuumKpa, kMaxVacuumKpa] are refused as bad numbers.
inline constexpr double kMaxVacuumKpa = 200.0;

/// `ERR <code> <message>` codes. Unless marked "closes", the connection stays open.
enum class ErrorCode : int {
  kSyntax = 400,            ///< unknown command, wrong field count, empty or non-ASCII line
  kNotAuthenticated = 401,  ///< a command other than HELLO before a successful HELLO
  kBadToken = 403,          ///< HELLO with a wrong or missing token (closes after 3 in a row)
  kUnknownId = 404,         ///< RESULT for an id the server never handed out
  kIdleTimeout = 408,       ///< no complete line for the idle time (closes)
  kOutOfOrder = 409,        ///< RESULT with nothing outstanding or for an old id, PICK while a
                            ///< pick is outstanding, a second HELLO
  kLineTooLong = 413,       ///< line over kMaxLineBytes (closes)
  kBadNumber = 422,         ///< an id or vacuum that is not a valid number in range
  kInternal = 500,          ///< the cell or the pick log failed; nothing was acknowledged
  kBusy = 503,              ///< too many connections (closes)
};

struct HelloCmd {
  std::string token;  ///< empty when HELLO came without one
};
struct PickCmd {};
struct ResultCmd {
  std::uint64_t id = 0;
  bool ok = false;
  std::optional<double> vacuum_kpa;  ///< kPa below ambient, when sent
};
struct StatusCmd {};
struct QuitCmd {};

using Command = std::variant<HelloCmd, PickCmd, ResultCmd, StatusCmd, QuitCmd>;

struct ParseError {
  ErrorCode code = ErrorCode::kSyntax;
  std::string message;  ///< one line of printable ASCII, never raw client bytes
};

/// Parses one request line given without its '\n' (a trailing '\r' is removed). Never throws.
std::variant<Command, ParseError> parse_command(std::string_view line);

/// `ERR <code> <message>\n`.
std::string format_error(ErrorCode code, std::string_view message);

/// A tool pose in the base frame as sent on the wire: X Y Z (mm), A B C (degrees), each rounded to
/// 3 decimals (and never -0).
using WirePose = std::array<double, 6>;
WirePose to_wire_pose(const Iso3& T_base_tool);

/// `X Y Z A B C` with 3 decimals.
std::string format_kuka_pose(const WirePose& pose);

/// Makes text safe for one reply line: printable ASCII only (others become '?'), at most
/// max_bytes bytes.
std::string sanitize_text(std::string_view text, std::size_t max_bytes = 200);

}  // namespace depal::io::robot

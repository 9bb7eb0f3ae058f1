#include "depal/interfaces/robot_protocol.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "depal/geometry/pose.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io::robot {

namespace {

bool is_field_byte(char c) {
  return c >= 0x21 && c <= 0x7e;
}
bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

std::vector<std::string_view> fields_of(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

ParseError error(ErrorCode code, std::string message) {
  return ParseError{code, std::move(message)};
}

// Ids are plain decimal digits (no sign, no spaces), 1 .. 2^63 - 1 so that SQLite can store them.
std::optional<std::uint64_t> parse_id(std::string_view s) {
  if (s.empty() || s.size() > 19) return std::nullopt;
  std::uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size()) return std::nullopt;
  if (v == 0 || v > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    return std::nullopt;
  return v;
}

std::variant<Command, ParseError> parse_result(const std::vector<std::string_view>& f) {
  if (f.size() != 3 && f.size() != 4)
    return error(ErrorCode::kSyntax, "usage: RESULT <id> OK|FAIL [<vacuum_kPa>]");
  const auto id = parse_id(f[1]);
  if (!id) return error(ErrorCode::kBadNumber, "id must be an integer from 1 to 2^63-1");
  ResultCmd r;
  r.id = *id;
  if (f[2] == "OK")
    r.ok = true;
  else if (f[2] != "FAIL")
    return error(ErrorCode::kSyntax, "expected OK or FAIL after the id");
  if (f.size() == 4) {
    const auto v = parse_double(f[3]);
    if (!v || !std::isfinite(*v) || std::abs(*v) > kMaxVacuumKpa)
      return error(ErrorCode::kBadNumber, "vacuum must be a number of kPa within +-200");
    r.vacuum_kpa = *v;
  }
  return Command{r};
}

}  // namespace

std::variant<Command, ParseError> parse_command(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  for (const char c : line)
    if (!is_field_byte(c) && !is_blank(c))
      return error(ErrorCode::kSyntax, "line has control or non-ASCII bytes");
  const auto f = fields_of(line);
  if (f.empty()) return error(ErrorCode::kSyntax, "empty line");
  const std::string_view word = f[0];
  const auto no_args = [&](Command c) -> std::variant<Command, ParseError> {
    if (f.size() != 1) return error(ErrorCode::kSyntax, std::string(word) + " takes no arguments");
    return c;
  };
  if (word == "HELLO") {
    if (f.size() > 2) return error(ErrorCode::kSyntax, "usage: HELLO [<token>]");
    return Command{HelloCmd{f.size() == 2 ? std::string(f[1]) : std::string()}};
  }
  if (word == "PICK") return no_args(PickCmd{});
  if (word == "RESULT") return parse_result(f);
  if (word == "STATUS") return no_args(StatusCmd{});
  if (word == "QUIT") return no_args(QuitCmd{});
  return error(ErrorCode::kSyntax, "unknown command '" + sanitize_text(word, 32) + "'");
}

std::string format_error(ErrorCode code, std::string_view message) {
  return "ERR " + std::to_string(static_cast<int>(code)) + " " + sanitize_text(message) + "\n";
}

WirePose to_wire_pose(const Iso3& T_base_tool) {
  const KukaAbc abc = kuka_from_rotation(T_base_tool.linear());
  const Vec3& t = T_base_tool.translation();
  WirePose p{t.x(), t.y(), t.z(), rad2deg(abc.a_rad), rad2deg(abc.b_rad), rad2deg(abc.c_rad)};
  for (double& x : p) {
    x = std::round(x * 1000.0) / 1000.0;
    if (x == 0.0) x = 0.0;  // no "-0.000" for a robot program
  }
  return p;
}

std::string format_kuka_pose(const WirePose& pose) {
  std::string out;
  char buf[40];
  for (size_t i = 0; i < pose.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.3f", pose[i]);
    if (i > 0) out += ' ';
    out += buf;
  }
  return out;
}

std::string sanitize_text(std::string_view text, std::size_t max_bytes) {
  std::string out;
  for (const char c : text.substr(0, max_bytes)) out += (c >= 0x20 && c <= 0x7e) ? c : '?';
  return out;
}

}  // namespace depal::io::robot

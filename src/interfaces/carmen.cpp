#include "depal/interfaces/carmen.hpp"

#include <zlib.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

namespace {

// Fields of a FLASER line after the ranges: laser pose (3), odometry pose (3), timestamp, host,
// logger timestamp.
constexpr size_t kTailFields = 9;

std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const size_t b = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

// The step (deg) for a beam count, per the CARMEN convention; 0 when the count is not supported.
double step_for_count(long long n) {
  switch (n) {
    case 180:
    case 181:
      return 1.0;
    case 360:
    case 361:
      return 0.5;
    default:
      return 0.0;
  }
}

class LineParser {
 public:
  LineParser(const std::string& name, int line, const std::vector<std::string_view>& tok)
      : name_(name), line_(line), tok_(tok) {}

  double number(size_t i, const char* what) const {
    const auto v = parse_double(tok_[i]);
    if (!v || !std::isfinite(*v))
      throw InputError(name_, line_,
                       std::string("FLASER: bad ") + what + " '" + std::string(tok_[i]) + "'");
    return *v;
  }
  CarmenPose pose(size_t i, const char* what) const {
    return {number(i, what), number(i + 1, what), number(i + 2, what)};
  }

 private:
  const std::string& name_;
  int line_;
  const std::vector<std::string_view>& tok_;
};

bool is_no_return(double r_m, const CarmenConfig& config) {
  if (!(r_m > 0.0) || r_m >= config.max_range_m) return true;
  for (double s : config.no_return_m)
    if (std::abs(r_m - s) < 0.0005) return true;
  return false;
}

CarmenScan parse_flaser(const std::vector<std::string_view>& tok, const std::string& name, int line,
                        const CarmenConfig& config) {
  if (tok.size() < 2) throw InputError(name, line, "FLASER: missing beam count");
  const auto n = parse_int(tok[1]);
  if (!n) throw InputError(name, line, "FLASER: bad beam count '" + std::string(tok[1]) + "'");
  const double step = step_for_count(*n);
  if (step == 0.0)
    throw InputError(name, line,
                     "FLASER: unsupported beam count " + std::to_string(*n) +
                         " (expected 180, 181, 360 or 361 over 180 deg)");
  const size_t count = static_cast<size_t>(*n);
  if (tok.size() != 2 + count + kTailFields)
    throw InputError(name, line,
                     "FLASER: expected " + std::to_string(2 + count + kTailFields) +
                         " fields for " + std::to_string(count) + " beams, got " +
                         std::to_string(tok.size()));
  const LineParser p(name, line, tok);
  CarmenScan s;
  s.line = line;
  s.start_angle_deg = -90.0;
  s.step_deg = step;
  s.scan.beams.resize(count);
  for (size_t i = 0; i < count; ++i) {
    const double r_m = p.number(2 + i, "range");
    Beam& b = s.scan.beams[i];
    b.angle_rad = deg2rad(s.start_angle_deg + static_cast<double>(i) * step);
    if (is_no_return(r_m, config)) {
      ++s.no_return_count;
    } else {
      b.range_mm = std::round(r_m * 1e6) / 1e3;  // metres -> mm, without binary round-off noise
    }
  }
  const size_t t = 2 + count;
  s.laser_pose = p.pose(t, "laser pose");
  s.odom_pose = p.pose(t + 3, "odometry pose");
  s.timestamp_s = p.number(t + 6, "timestamp");
  s.host = std::string(tok[t + 7]);
  s.logger_timestamp_s = p.number(t + 8, "logger timestamp");
  return s;
}

}  // namespace

CarmenLog parse_carmen_log(std::string_view text, const std::string& name,
                           const CarmenConfig& config) {
  CarmenLog log;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++log.line_count;
    const auto tok = tokens(line);
    if (tok.empty()) continue;
    if (tok[0] == "FLASER") {
      log.scans.push_back(parse_flaser(tok, name, log.line_count, config));
    } else if (tok[0].front() == '#') {
      ++log.skipped_messages["#"];
    } else {
      ++log.skipped_messages[std::string(tok[0])];
    }
  }
  return log;
}

CarmenLog read_carmen_log(const std::string& path, const CarmenConfig& config) {
  const std::unique_ptr<gzFile_s, int (*)(gzFile)> gz(gzopen(path.c_str(), "rb"), gzclose);
  if (!gz) throw InputError(path, 0, "cannot open");
  std::string text;
  char buf[1 << 16];
  while (true) {
    const int got = gzread(gz.get(), buf, sizeof buf);
    if (got < 0) {
      int err = 0;
      const char* msg = gzerror(gz.get(), &err);
      throw InputError(path, 0, std::string("corrupt gzip data: ") + msg);
    }
    if (got == 0) break;
    text.append(buf, static_cast<size_t>(got));
  }
  // A truncated stream ends gzread early without an error return; gzerror says Z_BUF_ERROR.
  int err = 0;
  const char* msg = gzerror(gz.get(), &err);
  if (err != Z_OK) throw InputError(path, 0, std::string("corrupt gzip data: ") + msg);
  return parse_carmen_log(text, path, config);
}

nlohmann::json carmen_header_json(const CarmenScan& s) {
  const auto pose = [](const CarmenPose& p) {
    return nlohmann::json{{"x_m", p.x_m}, {"y_m", p.y_m}, {"theta_rad", p.theta_rad}};
  };
  return {{"line", s.line},
          {"beams", s.scan.beams.size()},
          {"start_angle_deg", s.start_angle_deg},
          {"step_deg", s.step_deg},
          {"no_return_count", s.no_return_count},
          {"laser_pose", pose(s.laser_pose)},
          {"odom_pose", pose(s.odom_pose)},
          {"timestamp_s", s.timestamp_s},
          {"host", s.host},
          {"logger_timestamp_s", s.logger_timestamp_s}};
}

}  // namespace depal::io

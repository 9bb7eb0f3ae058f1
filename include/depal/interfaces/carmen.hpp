#pragma once
// CARMEN laser logs (gzip or plain text) as recorded with SICK LMS2xx scanners on mobile robots.
// Every `FLASER n r1 .. rn x y theta odom_x odom_y odom_theta timestamp host logger_timestamp`
// line becomes one scan; other message types (PARAM, ODOM, ...) are counted and skipped.
//
// Beam geometry (the CARMEN convention for a front SICK): the first beam at -90 deg, increasing
// counter-clockwise; n = 181 / 361 spans -90..+90 deg in steps of 1 / 0.5 deg, n = 180 / 360
// uses the same steps and drops the last beam. Other counts are rejected rather than guessed.

#include <map>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "depal/geometry/scan.hpp"

namespace depal::io {

struct CarmenConfig {
  /// Readings (m) the loggers write for "no return" (81.91 = 0x1FFF cm, 81.83 = LMS2xx cm-mode
  /// saturation, 50 = CARMEN's clip, 32.767 = 0x7FFF mm); a reading within 0.5 mm of one of
  /// them is no return.
  std::vector<double> no_return_m{81.91, 81.83, 50.0, 32.767};
  /// Readings at or beyond this (m) are no return: an LMS2xx measures at most 80 m.
  double max_range_m = 80.0;
};

/// A 2D pose in the log's odometry/world frame: metres and radians.
struct CarmenPose {
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
};

struct CarmenScan {
  PolarScan scan;                 ///< mm and radians in the laser frame; NaN range = no return
  int line = 0;                   ///< 1-based line number of the FLASER line in the log
  double start_angle_deg = 0;     ///< angle of beam 0 (deg)
  double step_deg = 0;            ///< angular step (deg)
  CarmenPose laser_pose;          ///< laser pose (corrected logs: the corrected pose)
  CarmenPose odom_pose;           ///< raw odometry pose of the robot
  double timestamp_s = 0;         ///< the message's own time stamp (s, Unix time or log-relative)
  std::string host;               ///< host name field
  double logger_timestamp_s = 0;  ///< the logger's receive time stamp (s)
  int no_return_count = 0;        ///< beams that are no return (sentinel, <= 0 or >= max)
};

struct CarmenLog {
  std::vector<CarmenScan> scans;
  std::map<std::string, int> skipped_messages;  ///< other message types (and `#` comments) by name
  int line_count = 0;                           ///< lines read
};

/// Parses the (already decompressed) text of a CARMEN log; `name` is used in error messages.
/// Throws InputError naming the line for a malformed FLASER line (bad count, bad number, missing
/// fields, unsupported beam count).
CarmenLog parse_carmen_log(std::string_view text, const std::string& name,
                           const CarmenConfig& config = {});

/// Reads a CARMEN log file, gzip-compressed or plain (zlib detects which); throws InputError for
/// an unreadable or corrupt file.
CarmenLog read_carmen_log(const std::string& path, const CarmenConfig& config = {});

/// The header fields of one scan as JSON (for scans.json): line, beams, angles, poses, stamps.
nlohmann::json carmen_header_json(const CarmenScan& scan);

}  // namespace depal::io

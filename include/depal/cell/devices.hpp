#pragma once
// The cell's devices as the flows see them: a robot that moves the tool, a vacuum gripper, a 2D
// line scanner and a 3D (swept) range sensor. Implemented by the simulator (depal::sim) and, for
// a real installation, by drivers. Poses are in the robot base frame, mm.

#include <optional>
#include <string>

#include "depal/geometry/scan.hpp"
#include "depal/geometry/types.hpp"

namespace depal::cell {

struct MoveResult {
  bool ok = false;
  std::string reason;       ///< why the robot refused (target outside the workspace, ...)
  double duration_s = 0.0;  ///< motion time (0 when refused)
};

class Robot {
 public:
  virtual ~Robot() = default;
  /// Current tool (TCP) pose in the base frame.
  virtual Iso3 pose() const = 0;
  /// Straight-line tool motion to T_base_tool; refused targets leave the robot where it is.
  virtual MoveResult move_linear(const Iso3& T_base_tool) = 0;
  /// Robot clock: total motion and dwell time so far (s).
  virtual double clock_s() const = 0;
  /// Waits in place (gripper dwell, sensor acquisition) and advances the clock.
  virtual void dwell(double seconds) = 0;
};

struct GripResult {
  bool holding = false;
  double vacuum_kpa = 0.0;    ///< reading at the attempt, kPa below ambient
  std::string reason;         ///< why nothing is held (no seal, the box is held down, ...)
  std::optional<int> object;  ///< what is held, when the device knows (the simulator does)
};

class Gripper {
 public:
  virtual ~Gripper() = default;
  /// Vacuum reading (kPa below ambient) with the cup where the tool is now; no lift.
  virtual double vacuum_kpa() = 0;
  /// Switches the vacuum on and lifts the box under the cup if it seals and comes free.
  virtual GripResult grip() = 0;
  /// Drops whatever is held.
  virtual void release() = 0;
};

class LineScanner {
 public:
  virtual ~LineScanner() = default;
  /// One scan line from the sensor where the robot holds it now.
  virtual PolarScan scan() = 0;
  /// Acquisition time of one scan line (s; the LMS200: 13 ms).
  virtual double scan_time_s() const = 0;
};

/// A swept range sensor (paper 000): scan lines taken while the robot moves the sensor straight
/// along its z axis, assembled into a 2.5D image through the calibrated mount.
class SweepScanner {
 public:
  virtual ~SweepScanner() = default;
  /// Sweeps length_mm from where the robot holds the sensor now, one line every step_mm; the
  /// cloud is in the pallet frame (rows = scan lines, NaN = no return). The caller moves the robot.
  virtual OrganizedCloud sweep(double length_mm, double step_mm) = 0;
};

}  // namespace depal::cell

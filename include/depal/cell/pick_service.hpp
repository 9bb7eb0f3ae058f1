#pragma once
// PickService: what a robot-controller front end (`depal serve`) needs from a cell.
//
// The front end asks for the next grasp, hands it to the robot, and reports back what the robot
// saw. The cell behind it (a simulated layer2d/sweep3d flow, or a real sensor) does the perception
// and the safety checks: it only ever returns poses of verified detections inside the workspace,
// and says why when it cannot (HumanIntervention).
//
// Frames and units (the internal convention of types.hpp): the grasp is the tool (TCP) pose in the
// robot base frame, T_base_tool (p_base = T_base_tool * p_tool), translation in mm, rotation as an
// orthonormal rotation; the front end converts it to KUKA X Y Z A B C (mm, degrees) on the wire.
//
// Protocol of use (the front end guarantees it): calls come from one thread at a time; at most one
// grasp is outstanding: after next_pick() returned a Grasp, the next call is report_result() with
// that grasp's id before next_pick() is called again.

#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "depal/geometry/types.hpp"

namespace depal::cell {

/// A grasp the robot should perform.
struct Grasp {
  std::uint64_t id = 0;                 ///< chosen by the service, unique during its lifetime
  Iso3 T_base_tool = Iso3::Identity();  ///< tool (TCP) pose at the grasp, robot base frame, mm
};

/// Nothing left to pick: the pallet is done. Further next_pick() calls keep returning it.
struct PalletEmpty {};

/// The cell cannot go on by itself (nothing verified after the re-view moves, an unreachable or
/// unsafe grasp, a sensor failure, ...). The next next_pick() tries again: an operator may have
/// fixed the cause in between.
struct HumanIntervention {
  std::string reason;  ///< one line of plain text for the operator
};

using NextPick = std::variant<Grasp, PalletEmpty, HumanIntervention>;

/// Counters since the service was constructed.
struct PickCounters {
  std::uint64_t picked = 0;         ///< report_result() calls with ok = true
  std::uint64_t failed = 0;         ///< report_result() calls with ok = false
  std::uint64_t interventions = 0;  ///< next_pick() calls that returned HumanIntervention
};

/// The bookkeeping of the protocol above that every PickService shares: grasp ids, the outstanding
/// grasp, the counters and the failures in a row. A breach of the protocol (a second next_pick()
/// before report_result(), a report for a grasp that is not outstanding) throws std::logic_error:
/// it is a bug of the front end, not a state of the cell.
class GraspLedger {
 public:
  /// Throws when a grasp is outstanding.
  void require_none_outstanding() const;
  /// A new grasp id (1, 2, ...), outstanding from now on. Throws when one is outstanding already.
  std::uint64_t issue();
  /// Closes the outstanding grasp `id` and counts it as picked (ok) or failed. Throws when `id`
  /// is not the outstanding grasp.
  void close(std::uint64_t id, bool ok);
  /// True when at least `limit` grasps in a row failed; the count then starts again, so the cell
  /// asks for help once per `limit` failures.
  bool take_failure_limit(int limit);
  void count_intervention() { ++counters_.interventions; }

  std::optional<std::uint64_t> outstanding() const { return outstanding_; }
  const PickCounters& counters() const { return counters_; }

 private:
  PickCounters counters_;
  std::uint64_t next_id_ = 1;
  std::optional<std::uint64_t> outstanding_;
  int failures_in_a_row_ = 0;
};

class PickService {
 public:
  virtual ~PickService() = default;

  /// Perceives (scans, sweeps, ...) as needed and decides the next grasp. May take a while (sensor
  /// moves, perception); it never throws for "nothing to do": that is PalletEmpty or
  /// HumanIntervention.
  virtual NextPick next_pick() = 0;

  /// The robot's report on the outstanding grasp `id`: ok = the box was lifted and placed;
  /// vacuum_kpa = the gripper's vacuum reading at the grasp in kPa below ambient, when the robot
  /// sent one.
  virtual void report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) = 0;

  virtual PickCounters status() const = 0;
};

}  // namespace depal::cell

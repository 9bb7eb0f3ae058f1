#pragma once
// The simulated cell devices: a robot with a trapezoidal velocity profile that refuses targets
// outside its workspace, a vacuum gripper whose reading depends on how much of the cup lies on a
// box face, and the LMS line scanner carried by the tool. They act on a Scene (pallet frame).

#include <memory>
#include <optional>
#include <vector>

#include "depal/algorithms/detect3d.hpp"
#include "depal/algorithms/model_db.hpp"
#include "depal/cell/cell_config.hpp"
#include "depal/cell/devices.hpp"
#include "depal/cell/sweep_flow.hpp"
#include "depal/sim/lms_scanner.hpp"
#include "depal/sim/scene.hpp"
#include "depal/sim/sweep.hpp"

namespace depal::sim {

/// The real installation, which may differ from what the cell believes (CellConfig): e.g. the
/// true sensor mount when T_tool_sensor comes from a noisy calibration.
struct CellTruth {
  Iso3 T_base_pallet = Iso3::Identity();
  Iso3 T_tool_sensor = Iso3::Identity();
  static CellTruth from(const cell::CellConfig& c) { return {c.T_base_pallet, c.T_tool_sensor}; }
};

/// Time (s) of a rest-to-rest move over `distance` with speed and acceleration limits
/// (trapezoidal profile; triangular when the cruise speed is never reached).
double trapezoid_time_s(double distance, double speed, double accel);

class SimRobot : public cell::Robot {
 public:
  SimRobot(const cell::Workspace& workspace, const cell::MotionLimits& limits,
           const Iso3& T_base_tool_start);
  Iso3 pose() const override { return pose_; }
  cell::MoveResult move_linear(const Iso3& T_base_tool) override;
  double clock_s() const override { return clock_s_; }
  void dwell(double seconds) override { clock_s_ += seconds; }
  /// Time the move to T_base_tool would take (no motion).
  double move_time_s(const Iso3& T_base_tool) const;

 private:
  cell::Workspace workspace_;
  cell::MotionLimits limits_;
  Iso3 pose_;
  double clock_s_ = 0.0;
};

/// Cup-on-face model: the fraction f of the square cup (sampled on a grid) lying on the top face
/// of the box under it gives vacuum = max_vacuum * f^6, so any leak path (an edge, a gap between
/// boxes) drops the reading far below the threshold while a fully seated cup reads max_vacuum.
class SimGripper : public cell::Gripper {
 public:
  SimGripper(const cell::GripperConfig& config, const CellTruth& truth, const cell::Robot& robot,
             Scene& scene);
  double vacuum_kpa() override;
  cell::GripResult grip() override;
  void release() override { held_.reset(); }
  std::optional<int> held() const { return held_; }
  /// Box under the cup and the fraction of the cup on its top face (index -1 when none).
  std::pair<int, double> contact() const;

 private:
  cell::GripperConfig config_;
  CellTruth truth_;
  const cell::Robot& robot_;
  Scene& scene_;
  std::optional<int> held_;
};

class SimLineScanner : public cell::LineScanner {
 public:
  SimLineScanner(const LmsConfig& config, const CellTruth& truth, const cell::Robot& robot,
                 const Scene& scene);
  PolarScan scan() override;
  double scan_time_s() const override { return 0.013; }  ///< LMS200 (paper 001)
  Iso3 T_pallet_sensor() const;                          ///< true sensor pose now

 private:
  LmsScanner lms_;
  CellTruth truth_;
  const cell::Robot& robot_;
  const Scene& scene_;
};

/// The swept LMS of paper 000 (SweepSensor) carried by the tool: it sweeps from the true sensor
/// pose along the true sensor z, and expresses the points through the mount the cell believes
/// (CellConfig::T_tool_sensor), so that a calibration error shows in the image as it would.
class SimSweepScanner : public cell::SweepScanner {
 public:
  SimSweepScanner(const LmsConfig& lms, const CellTruth& truth, const Iso3& T_tool_sensor_believed,
                  const cell::Robot& robot, const Scene& scene);
  OrganizedCloud sweep(double length_mm, double step_mm) override;

 private:
  LmsConfig lms_;
  CellTruth truth_;
  Iso3 T_tool_sensor_believed_;
  const cell::Robot& robot_;
  const Scene& scene_;
  int sweeps_ = 0;
};

/// One sweep's detector result, kept for diagnostics (why a box was not unloaded).
struct SweepRecord {
  cell::SweepView view;
  algo::Detect3dResult result;  ///< without the filtered image and the edge map (memory)
  std::shared_ptr<const algo::ModelDatabase> db;
};

/// A whole simulated cell around one scene: what `depal run`, the evaluations and the tests use.
/// The robot starts above the place pose. Not copyable (the devices refer to each other).
struct SimCell {
  SimCell(const cell::CellConfig& config, Scene scene, const CellTruth& truth,
          std::uint64_t seed = 1);
  SimCell(const SimCell&) = delete;
  SimCell& operator=(const SimCell&) = delete;

  cell::CellConfig config;  ///< what the cell believes
  CellTruth truth;          ///< what is real
  Scene scene;
  SimRobot robot;
  SimGripper gripper;
  SimLineScanner line_scanner;    ///< LMS200 of paper 001 (0.25 deg, 10 mm, 5 mm)
  SimSweepScanner sweep_scanner;  ///< the sweep LMS of paper 000 (SweepConfig::default_lms)
  /// The detector's results of the sweeps taken of the scene as it is now (since the last box
  /// was lifted), when the perception reports them (record_sweep).
  std::vector<SweepRecord> sweeps_of_scene;
  void record_sweep(const algo::Detect3dResult& result, const cell::SweepView& view,
                    const std::shared_ptr<const algo::ModelDatabase>& db);

 private:
  int recorded_present_ = -1;  ///< boxes present when sweeps_of_scene was taken
};

}  // namespace depal::sim

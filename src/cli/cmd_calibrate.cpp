// depal calibrate: sensor-to-tool calibration (absolute orientation) from PAIRS.csv.

#include <cmath>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "depal/algorithms/calibration.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/interfaces/error.hpp"
#include "depal/interfaces/json_fields.hpp"
#include "depal/interfaces/pairs_csv.hpp"

namespace depal::cli {

namespace {

nlohmann::json numbers_or_null(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr));
  return a;
}

struct CalibrateOptions {
  std::string pairs;
  bool json = false;
};

int run_calibrate(const CalibrateOptions& o) {
  const io::PointPairs pairs = io::read_pairs_csv(o.pairs);
  const algo::CalibrationResult r = algo::calibrate_sensor_to_tool(pairs.p_sensor, pairs.p_tool);
  if (!r.ok) throw io::InputError(o.pairs, 0, "calibration refused: " + r.reason);
  if (o.json) {
    nlohmann::json T = io::pose_to_json(r.T_tool_sensor);
    T["matrix"] = to_row_major(r.T_tool_sensor);
    const nlohmann::json out = {{"T_tool_sensor", T},
                                {"rms_mm", r.rms_mm},
                                {"residuals_mm", numbers_or_null(r.residuals_mm)},
                                {"leave_one_out_mm", numbers_or_null(r.leave_one_out_mm)}};
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  const nlohmann::json pose = io::pose_to_json(r.T_tool_sensor);
  std::cout << "T_tool_sensor (p_tool = R p_sensor + t) from " << pairs.p_sensor.size()
            << " pairs\n  position_mm     " << pose["position_mm"].dump() << "\n  quaternion_wxyz "
            << pose["quaternion_wxyz"].dump() << "\n  rms_mm " << r.rms_mm << "\n";
  for (size_t i = 0; i < r.residuals_mm.size(); ++i)
    std::cout << "  pair " << i << " (line " << pairs.line[i] << "): residual " << r.residuals_mm[i]
              << " mm, leave-one-out " << r.leave_one_out_mm[i] << " mm\n";
  return kExitOk;
}

const bool registered = register_command(
    "calibrate", "Sensor-to-tool calibration (absolute orientation) from PAIRS.csv",
    [](CLI::App& app) -> std::function<int()> {
      auto o = std::make_shared<CalibrateOptions>();
      app.add_option("--pairs", o->pairs,
                     "PAIRS.csv: sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm per point pair")
          ->required();
      app.add_flag("--json", o->json, "print the result as JSON");
      return [o] { return run_calibrate(*o); };
    });

}  // namespace

}  // namespace depal::cli

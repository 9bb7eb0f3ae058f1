#pragma once
// Output of `depal run`: the result JSON of the issue and the HTML report (inline SVG top views
// of the pallet before each pick with the detections and the grasp, a timeline, every step).

#include <nlohmann/json.hpp>
#include <string>

#include "depal/cell/flow_log.hpp"
#include "depal/sim/unload.hpp"

namespace depal::io {

/// {"picks": [{"box", "grasp": {"position_mm", "quaternion_wxyz"} (pallet frame), "ok",
/// "cycle_s", "perception_s", "reason" (failed picks)}], "picked", "failed", "interventions",
/// "intervention_reasons", "time_s", "perception_s", "picks_per_hour", "left"}
nlohmann::json run_result_json(const sim::UnloadResult& result);

struct ReportInput {
  std::string title;        ///< e.g. "layer2d unloading of SCENE.json"
  const sim::Scene* scene;  ///< the scene (box poses; present flags are taken per pick)
  const sim::UnloadResult* result;
  const cell::FlowLog* log;
  Iso3 T_base_pallet = Iso3::Identity();
};

/// A self-contained HTML page (no external resources).
std::string format_run_report_html(const ReportInput& in);
/// Writes DIR/report.html atomically; returns its path.
std::string write_run_report(const std::string& dir, const ReportInput& in);

}  // namespace depal::io

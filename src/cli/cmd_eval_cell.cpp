// depal eval-cell: the cell's bars in simulation (issue 4).

#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "depal/interfaces/models_json.hpp"
#include "depal/sim/eval_cell.hpp"
#include "perception.hpp"

namespace depal::cli {

namespace {

struct EvalCellOptions {
  std::string mode, perception = "real";
  std::string models;  ///< sweep3d: MODELS.json with the pallets' box types (default: the two)
  int count = 100;
  std::uint64_t seed = 1;
  bool json = false;
};

nlohmann::json calibration_json(const sim::CalibrationEval& c) {
  return {{"trials", c.trials},
          {"refused", c.refused},
          {"rotation_mean_deg", c.rotation_mean_deg},
          {"rotation_max_deg", c.rotation_max_deg},
          {"translation_mean_mm", c.translation_mean_mm},
          {"translation_max_mm", c.translation_max_mm},
          {"rms_mean_mm", c.rms_mean_mm}};
}

int print_pallets(const EvalCellOptions& o, const sim::PalletEval& e) {
  nlohmann::json reasons = nlohmann::json::object();
  for (const auto& [why, n] : e.intervention_reasons) reasons[why] = n;
  nlohmann::json left_reasons = nlohmann::json::object();
  for (const auto& [why, n] : e.left_reasons) left_reasons[why] = n;
  const nlohmann::json j = {{"mode", o.mode},
                            {"perception", o.perception},
                            {"pallets", e.pallets},
                            {"pallets_cleared", e.pallets_cleared},
                            {"boxes", e.boxes},
                            {"picked", e.picked},
                            {"failed", e.failed},
                            {"left", e.left},
                            {"left_reasons", left_reasons},
                            {"left_boxes", e.left_details},
                            {"held_down_attempts", e.held_down_attempts},
                            {"off_face_grasps", e.off_face_grasps},
                            {"grasp_offset_mean_mm", e.offset_mean_mm},
                            {"grasp_offset_max_mm", e.offset_max_mm},
                            {"yaw_error_mean_deg", e.yaw_error_mean_deg},
                            {"yaw_error_max_deg", e.yaw_error_max_deg},
                            {"interventions", e.interventions},
                            {"intervention_reasons", reasons},
                            {"sweeps", e.sweeps},
                            {"image_reuses", e.image_reuses},
                            {"joint_probes", e.joint_probes},
                            {"joint_probe_leaks", e.joint_probe_leaks},
                            {"probed_picks", e.probed_picks},
                            {"picks_per_hour", e.picks_per_hour},
                            {"cycle_mean_s", e.cycle_mean_s},
                            {"perception_per_pick_ms", e.perception_per_pick_ms},
                            {"perception_fraction", e.perception_fraction}};
  if (o.json) {
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::printf(
      "%s, %s perception: %d pallets, %d boxes\n  unloaded %d (pallets cleared %d/%d), failed "
      "grasps %d, left %d\n  grasps of a box under another: %d; grasps > 15 mm off the top "
      "centre: %d\n  grasp offset mean %.2f mm, max %.2f mm; yaw error mean %.2f deg, max %.2f "
      "deg\n  interventions %d\n",
      o.mode.c_str(), o.perception.c_str(), e.pallets, e.boxes, e.picked, e.pallets_cleared,
      e.pallets, e.failed, e.left, e.held_down_attempts, e.off_face_grasps, e.offset_mean_mm,
      e.offset_max_mm, e.yaw_error_mean_deg, e.yaw_error_max_deg, e.interventions);
  for (const auto& [why, n] : e.intervention_reasons) std::printf("    %dx %s\n", n, why.c_str());
  if (!e.left_details.empty()) {
    std::printf("  boxes left, by reason:\n");
    for (const auto& [why, n] : e.left_reasons) std::printf("    %dx %s\n", n, why.c_str());
    for (const std::string& d : e.left_details) std::printf("      %s\n", d.c_str());
  }
  if (e.sweeps > 0)
    std::printf(
        "  %d sweeps, image re-used after %d picks; %d joint probes (%d leaked), %d picks "
        "of boxes the joint probe verified\n",
        e.sweeps, e.image_reuses, e.joint_probes, e.joint_probe_leaks, e.probed_picks);
  std::printf(
      "  %.0f picks per hour, cycle %.2f s per pick, perception %.3f ms per pick (%.3f%% "
      "of the time)\n",
      e.picks_per_hour, e.cycle_mean_s, e.perception_per_pick_ms, 100.0 * e.perception_fraction);
  return kExitOk;
}

int run_eval_cell(const EvalCellOptions& o) {
  if (o.count < 1) throw std::invalid_argument("--count must be >= 1");
  if (o.mode == "calibration") {
    const sim::CalibrationEval c = sim::evaluate_calibration(o.count, o.seed);
    if (o.json) {
      std::cout << calibration_json(c).dump(2) << "\n";
    } else {
      std::printf(
          "calibration, 5 pairs, 1 mm sensor noise, %d trials (%d refused):\n  rotation "
          "error mean %.3f deg (max %.3f), translation error mean %.3f mm (max %.3f), "
          "rms %.3f mm\n",
          c.trials, c.refused, c.rotation_mean_deg, c.rotation_max_deg, c.translation_mean_mm,
          c.translation_max_mm, c.rms_mean_mm);
    }
    return kExitOk;
  }
  if (!o.models.empty() && o.mode != "sweep3d")
    throw std::invalid_argument("--models applies to --mode sweep3d only");
  const std::vector<algo::BoxModel> models =
      o.models.empty() ? std::vector<algo::BoxModel>{} : io::read_models_json(o.models);
  const sim::Perception perception = make_perception(o.perception, models);
  if (o.mode == "table3") {
    const sim::Table3Eval t = sim::evaluate_table3(perception, o.seed, o.count);
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& r : t.rows)
      rows.push_back({{"position_mm", {r.position_mm.x(), r.position_mm.y()}},
                      {"measurements", r.measurements},
                      {"missed", r.missed},
                      {"position_mean_mm", r.position_mean_mm},
                      {"position_std_mm", r.position_std_mm},
                      {"orientation_mean_deg", r.orientation_mean_deg},
                      {"orientation_std_deg", r.orientation_std_deg}});
    if (o.json) {
      std::cout << nlohmann::json{{"perception", o.perception},
                                  {"positions", rows},
                                  {"position_mean_mm", t.position_mean_mm},
                                  {"orientation_mean_deg", t.orientation_mean_deg},
                                  {"calibration", calibration_json(t.calibration)}}
                       .dump(2)
                << "\n";
      return kExitOk;
    }
    std::printf(
        "Table 3 in simulation (%s perception, calibration error included)\n"
        "pos   x_mm   y_mm  n miss  pos_mean  pos_std  ori_mean  ori_std\n",
        o.perception.c_str());
    for (size_t i = 0; i < t.rows.size(); ++i) {
      const auto& r = t.rows[i];
      std::printf("%3zu %6.0f %6.0f %2d %4d %9.2f %8.2f %9.3f %8.3f\n", i + 1, r.position_mm.x(),
                  r.position_mm.y(), r.measurements, r.missed, r.position_mean_mm,
                  r.position_std_mm, r.orientation_mean_deg, r.orientation_std_deg);
    }
    std::printf(
        "overall: position error %.2f mm, orientation error %.3f deg (paper: about 15 mm, "
        "3 deg)\ncalibrations: rotation error mean %.3f deg, translation %.3f mm\n",
        t.position_mean_mm, t.orientation_mean_deg, t.calibration.rotation_mean_deg,
        t.calibration.translation_mean_mm);
    return kExitOk;
  }
  return print_pallets(o, sim::evaluate_pallets(sim::parse_pallet_mode(o.mode), o.count, o.seed,
                                                perception, models));
}

const bool registered = register_command(
    "eval-cell", "Measure the cell's bars in simulation (pallets, calibration, Table 3)",
    [](CLI::App& app) -> std::function<int()> {
      auto o = std::make_shared<EvalCellOptions>();
      app.add_option("--mode", o->mode, "layer2d, sweep3d, calibration or table3")->required();
      app.add_option("--count", o->count,
                     "pallets (layer2d/sweep3d), trials (calibration) or measurements per "
                     "position (table3); default 100");
      app.add_option("--seed", o->seed, "first seed (default 1)");
      app.add_option("--perception", o->perception, "real or oracle (default real)");
      app.add_flag("--json", o->json, "print JSON");
      app.add_option("--models", o->models,
                     "sweep3d: MODELS.json with the pallets' box types (default: carton and tray)");
      return [o] { return run_eval_cell(*o); };
    });

}  // namespace

}  // namespace depal::cli

#pragma once
// JSON documents of the 2D layer mode: the scan2d result, simulate2d's truth.json and the eval2d
// report. Files use mm and degrees, in the scanner frame (x along the 0-degree beam, y toward
// positive beam angles).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "depal/algorithms/grasp2d.hpp"
#include "depal/algorithms/layer_scan.hpp"
#include "depal/sim/layer_eval.hpp"
#include "depal/sim/layer_scene.hpp"

namespace depal::io {

const char* method_name(algo::SegmentationMethod method);
/// "paper" or "robust"; throws std::invalid_argument otherwise.
algo::SegmentationMethod parse_method(const std::string& name);

/// {"x_mm", "y_mm", "sides_deg": [a1, a2], "magnitude_deg"}.
nlohmann::json corner_json(const algo::Corner& corner);

/// The scan2d result: {"corners", "segments", "rho_mm", "t_split_mm", "method", "timings_us",
/// and "grasps" when plans are given (one per corner)}.
nlohmann::json scan2d_result_json(const algo::LayerScanResult& result,
                                  algo::SegmentationMethod method,
                                  const std::vector<algo::GraspPlan>* grasps = nullptr);

/// One truth.json entry: the scan file, the set-up and the visible corners.
nlohmann::json layer_sample_json(const sim::LayerScanSample& sample, const std::string& scan_file);

/// The eval2d report: both methods with the boundary band and strictly.
nlohmann::json eval2d_json(const sim::LayerScanSetConfig& set, const sim::CornerEvalConfig& eval,
                           const sim::CornerEvalResult& paper, const sim::CornerEvalResult& robust,
                           const sim::CornerEvalResult& paper_strict,
                           const sim::CornerEvalResult& robust_strict);

}  // namespace depal::io

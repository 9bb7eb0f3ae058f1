#pragma once
// The detectors of the perception issues, adapted to what the flows consume: the 2D corner
// detector of issue 2 (algo::analyse_layer_scan) as a LayerDetector and the 3D box detector of
// issue 3 (algo::detect_boxes) as a SweepDetector.

#include <functional>
#include <memory>
#include <vector>

#include "depal/algorithms/box_model.hpp"
#include "depal/algorithms/detect3d.hpp"
#include "depal/algorithms/layer_scan.hpp"
#include "depal/algorithms/model_db.hpp"
#include "depal/cell/layer_flow.hpp"
#include "depal/cell/sweep_flow.hpp"

namespace depal::cell {

/// The paper 001 scan-line detector on the scan the flow took at its scan height: valid beams,
/// segmentation, convex 90-degree corners with both sides seen over >= min_side_mm, in the sensor
/// frame. The flow verifies them (Layer2dFlow). Default: the robust method for the LMS200.
/// The detector keeps its scratch buffers between calls (one flow, one thread).
LayerDetector make_layer_detector(
    const algo::LayerScanConfig& config =
        algo::LayerScanConfig::for_method(algo::SegmentationMethod::kRobust));

/// Sees the detector's full result of every sweep (stages, vertices, the trace of every tested
/// hypothesis) with the view and the model database it ran with: for diagnostics, e.g. why a box
/// was not unloaded.
using SweepObserver = std::function<void(const algo::Detect3dResult& result, const SweepView& view,
                                         const std::shared_ptr<const algo::ModelDatabase>& db)>;

/// The paper 000 pipeline with the swept-LMS settings (algo::Detect3dConfig::sweep()) over the
/// given models, its rays those of the sweep that took the image (SensorRays::swept from the
/// view's start along its motion); every box it returns has passed its verification. The cloud
/// is in the pallet frame (z up), as the SweepScanner delivers it. `observer` (optional) sees
/// every sweep's full result.
SweepDetector make_sweep_detector(const std::vector<algo::BoxModel>& models,
                                  SweepObserver observer = {});

}  // namespace depal::cell

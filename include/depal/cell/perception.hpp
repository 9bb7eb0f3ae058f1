#pragma once
// The detectors of the perception issues, adapted to what the flows consume: the 2D corner
// detector of issue 2 (algo::analyse_layer_scan) as a LayerDetector and the 3D box detector of
// issue 3 (algo::detect_boxes) as a SweepDetector.

#include <vector>

#include "depal/algorithms/box_model.hpp"
#include "depal/algorithms/layer_scan.hpp"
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

/// The paper 000 pipeline with the swept-LMS settings (algo::Detect3dConfig::sweep()) over the
/// given models, its rays those of the sweep that took the image (SensorRays::swept from the
/// view's start along its motion); every box it returns has passed its verification. The cloud
/// is in the pallet frame (z up), as the SweepScanner delivers it.
SweepDetector make_sweep_detector(const std::vector<algo::BoxModel>& models);

}  // namespace depal::cell

#pragma once
// The detectors of the perception issues, adapted to what the flows consume: the 3D box
// detector of issue 3 (algo::detect_boxes) as a SweepDetector.

#include <vector>

#include "depal/algorithms/box_model.hpp"
#include "depal/cell/sweep_flow.hpp"

namespace depal::cell {

/// The paper 000 pipeline with the swept-LMS settings (algo::Detect3dConfig::sweep()) over the
/// given models; every box it returns has passed its verification. The cloud is in the pallet
/// frame (z up), as the SweepScanner delivers it.
SweepDetector make_sweep_detector(const std::vector<algo::BoxModel>& models);

}  // namespace depal::cell

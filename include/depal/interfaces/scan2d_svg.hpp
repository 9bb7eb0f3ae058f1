#pragma once
// SVG picture of one scan2d result, in the scanner frame seen from above (x right, y up): the
// sensor, the beams' end points, the fitted segments, the corners with their sides and, when
// given, the grasp and vacuum-test points.

#include <string>
#include <vector>

#include "depal/algorithms/grasp2d.hpp"
#include "depal/algorithms/layer_scan.hpp"

namespace depal::io {

std::string scan2d_svg(const PolarScan& scan, const algo::LayerScanResult& result,
                       const std::vector<algo::GraspPlan>* grasps = nullptr);

}  // namespace depal::io

#pragma once
// Perfect perception from the simulator's ground truth, for evaluating the cell (flows, safety
// gate, timing) apart from perception errors: `depal run --perception oracle`. It sees what the
// real detectors could at best see: 2D, the convex box corners cut by the scan plane that face
// the sensor and are in its line of sight; 3D, the boxes that show in enough pixels of the image.

#include "depal/cell/layer_flow.hpp"
#include "depal/cell/sweep_flow.hpp"
#include "depal/sim/sim_cell.hpp"

namespace depal::sim {

/// Corners at the true sensor pose of `scanner`, expressed in the sensor frame, exact, with each
/// side's full length (a detector that saw both sides whole); no faces.
cell::LayerDetector oracle_layer_detector(const Scene& scene, const SimLineScanner& scanner);

/// Every box labelled in at least min_pixels valid pixels, at its true pose (verified).
cell::SweepDetector oracle_sweep_detector(const Scene& scene, int min_pixels = 200);

}  // namespace depal::sim

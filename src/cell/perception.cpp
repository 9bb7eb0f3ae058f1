#include "depal/cell/perception.hpp"

#include <memory>
#include <stdexcept>

namespace depal::cell {

LayerDetector make_layer_detector(const algo::LayerScanConfig& config) {
  struct State {
    algo::LayerScanConfig config;
    algo::ScanLineWorkspace workspace;
    algo::LayerScanResult result;
  };
  auto state = std::make_shared<State>();
  state->config = config;
  return [state](const PolarScan& scan) {
    algo::analyse_layer_scan(scan, state->config, state->workspace, state->result);
    LayerDetection d;
    d.corners = state->result.corners;
    for (const algo::ScanLineSegment& s : state->result.segmentation.segments)
      d.faces.push_back({s.start, s.end, s.line.normal});
    return d;
  };
}

SweepDetector make_sweep_detector(const std::vector<algo::BoxModel>& models,
                                  SweepObserver observer) {
  if (models.empty()) throw std::invalid_argument("3D detector: no box models");
  auto db = std::make_shared<const algo::ModelDatabase>(algo::build_model_database(models));
  auto names = std::make_shared<std::vector<std::string>>();
  for (const auto& m : models) names->push_back(m.name);
  return [db, names, observer](const OrganizedCloud& cloud, const SweepView& view) {
    // The rays of this sweep: from the sensor's path, in the scan plane through each point (not
    // the parallel default, which puts every viewpoint straight above and so misjudges what the
    // sensor could see beside tall boxes and which joints its scan lines cross).
    algo::Detect3dConfig config = algo::Detect3dConfig::sweep();
    config.rays_cloud =
        algo::SensorRays::swept(view.T_pallet_sensor_start.translation(), view.motion());
    const algo::Detect3dResult r = algo::detect_boxes(cloud, *db, config);
    if (observer) observer(r, view, db);
    std::vector<BoxDetection> out;
    for (const algo::DetectedBox& b : r.boxes) {
      BoxDetection d;
      d.T_pallet_box = b.box.T_world_box;
      d.size_mm = b.box.size_mm;
      d.model = (*names)[static_cast<size_t>(b.model)];
      d.verified = true;  // recognise_boxes returns verified boxes only
      d.free = b.free;
      if (!b.free) d.not_free_reason = b.reason;
      d.score = b.coverage;
      out.push_back(std::move(d));
    }
    return out;
  };
}

}  // namespace depal::cell

#include "depal/cell/perception.hpp"

#include <algorithm>
#include <memory>
#include <stdexcept>

#include "depal/algorithms/box_evidence.hpp"
#include "depal/algorithms/box_refine.hpp"
#include "depal/cell/joint_probe.hpp"
#include "depal/geometry/box_overlap.hpp"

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

namespace {

BoxDetection adapt(const algo::DetectedBox& b, const std::vector<std::string>& names) {
  BoxDetection d;
  d.T_pallet_box = b.box.T_world_box;
  d.size_mm = b.box.size_mm;
  d.model = names[static_cast<size_t>(b.model)];
  d.verified = !b.may_be_touching_boxes;
  d.free = b.free;
  if (!b.free) d.not_free_reason = b.reason;
  d.score = b.coverage;
  return d;
}

/// Where the joints of touching boxes that could make b's grasp face would run (pallet frame).
std::vector<Vec3> joint_probes(const algo::DetectedBox& b, const std::vector<Vec3>& model_sizes,
                               double tolerance_mm) {
  const algo::FaceFrame f = algo::face_frame(b.box, b.grasp_face);
  std::vector<Vec3> out;
  for (const Vec2& q : joint_probe_points(2.0 * f.half, model_sizes, tolerance_mm))
    out.push_back(f.centre + q.x() * f.u + q.y() * f.v);
  return out;
}

// See make_sweep_detector: the cell's limit on the grasp normal's standard error (deg).
constexpr double kCellMaxNormalSigmaDeg = 2.0;

}  // namespace

SweepDetector make_sweep_detector(const std::vector<algo::BoxModel>& models,
                                  SweepObserver observer) {
  if (models.empty()) throw std::invalid_argument("3D detector: no box models");
  auto db = std::make_shared<const algo::ModelDatabase>(algo::build_model_database(models));
  auto names = std::make_shared<std::vector<std::string>>();
  auto sizes = std::make_shared<std::vector<Vec3>>();
  for (const auto& m : models) {
    names->push_back(m.name);
    sizes->push_back(m.size_mm);
  }
  return [db, names, sizes, observer](const OrganizedCloud& cloud, const SweepView& view) {
    // The rays of this sweep: from the sensor's path, in the scan plane through each point (not
    // the parallel default, which puts every viewpoint straight above and so misjudges what the
    // sensor could see beside tall boxes and which joints its scan lines cross).
    algo::Detect3dConfig config = algo::Detect3dConfig::sweep();
    // The grasp normal matters to the cell only through the cup's seal, which the vacuum reading
    // checks at every grasp, and the bellows cup seals on faces a few degrees off its axis: the
    // detector's refusal at 0.4 deg (eval3d's 1 deg bar at 2.5 standard errors) would leave
    // boxes whose small grasp face alone fixes the normal (a 250 x 100 mm face: 0.45-0.6 deg) to
    // a human (eval-cell --models D.json: 3 of 228 boxes, 2 interventions). Refused here only
    // when the standard error exceeds this.
    config.refinement.max_normal_sigma_deg = kCellMaxNormalSigmaDeg;
    config.rays_cloud =
        algo::SensorRays::swept(view.T_pallet_sensor_start.translation(), view.motion());
    const algo::Detect3dResult r = algo::detect_boxes(cloud, *db, config);
    if (observer) observer(r, view, db);
    std::vector<BoxDetection> out;
    for (const algo::DetectedBox& b : r.boxes) out.push_back(adapt(b, *names));
    if (r.recognition.rejections[static_cast<size_t>(algo::Rejection::kAmbiguousTiling)] == 0)
      return out;
    // Faces refused only because touching boxes could make them: recognition once more on the
    // same features with that refusal deferred; those clear of every verified box are returned
    // unverified, with the joints the cell's vacuum probe must rule out.
    algo::RecognitionConfig deferred = config.recognition;
    deferred.refuse_ambiguous_tiling = false;
    const algo::SensorRays rays_detect = config.rays_cloud.transformed(r.T_detect_cloud);
    algo::RecognitionResult again =
        algo::recognise_boxes(r.cloud_detect, r.vertices, *db, rays_detect, deferred, r.regions);
    // The grasp pose refinement of detect_boxes, for these too (without it a tilted carton's
    // grasp lay 7.2 mm off: eval-cell sweep3d pallet 190).
    std::vector<algo::BoxRefinement> refined;
    if (config.refine)
      refined = algo::refine_detected_boxes(r.cloud_detect, rays_detect, config.refinement,
                                            again.boxes, &cloud, r.T_detect_cloud.linear());
    algo::choose_grasp(again.boxes, config.grasp);  // what lies on which (DetectedBox::free)
    const Iso3 T_cloud_detect = r.T_detect_cloud.inverse();
    for (size_t i = 0; i < again.boxes.size(); ++i) {
      algo::DetectedBox b = again.boxes[i];
      if (!b.may_be_touching_boxes) continue;
      // detect_boxes' refusal of a grasp normal the data do not fix, for these too.
      if (i < refined.size() && refined[i].normal_not_fixed) continue;
      b.box.T_world_box = T_cloud_detect * b.box.T_world_box;
      if (std::any_of(r.boxes.begin(), r.boxes.end(), [&](const algo::DetectedBox& v) {
            return boxes_overlap(v.box, b.box, config.recognition.overlap_margin_mm);
          }))
        continue;
      BoxDetection d = adapt(b, *names);
      d.probe_points_pallet = joint_probes(b, *sizes, config.recognition.tiling_tolerance_mm);
      if (!d.probe_points_pallet.empty()) out.push_back(std::move(d));
    }
    return out;
  };
}

}  // namespace depal::cell

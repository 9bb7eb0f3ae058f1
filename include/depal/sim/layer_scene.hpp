#pragma once
// Layered pallets of identical boxes and the 2D layer scan of paper 001, with the ground truth
// for evaluating corner detection. Seeded and deterministic.
//
// Frames: world = pallet frame (see scene.hpp). The sensor frame S has its x-y plane horizontal
// at the top layer's mid height (eq. 1), z up; scans and truth corners are in S (mm).

#include <array>
#include <cstdint>
#include <vector>

#include "depal/sim/lms_scanner.hpp"
#include "depal/sim/scene.hpp"

namespace depal::sim {

/// How the boxes of a layer are arranged.
enum class LayerPattern {
  kGrid,       ///< a grid with one yaw per layer (arbitrary), small per-box jitter
  kScattered,  ///< every box at its own arbitrary yaw and position (no overlaps)
};

struct LayeredPalletConfig {
  Pallet pallet;
  Vec3 box_size_mm{320.0, 240.0, 120.0};  ///< L, W, H of every box (full edge lengths)
  int layers = 3;                         ///< number of layers (>= 1)
  LayerPattern pattern = LayerPattern::kGrid;
  double gap_min_mm = 2.0;  ///< gap between neighbouring grid boxes, drawn per layer
  double gap_max_mm = 25.0;
  double yaw_jitter_deg = 2.0;      ///< per-box yaw noise around the layer yaw (kGrid)
  double position_jitter_mm = 3.0;  ///< per-box position noise (kGrid)
  /// Fraction of the top layer's boxes removed at random (a partly unloaded layer), in [0, 1).
  double top_removed_fraction = 0.3;
  int scattered_boxes = 6;  ///< boxes attempted per layer with kScattered
  /// kGrid: the yaw (deg, pallet frame) of layer k is layer_yaws_deg[k % size]; empty = drawn at
  /// random in [0, 180) (the draw is made either way, so a sample's other draws do not change).
  std::vector<double> layer_yaws_deg;
  /// Boxes above the first layer stand only where their centre of mass lies on the top face of a
  /// box of the layer below (a stable stack); false = any footprint on the pallet.
  bool require_support = false;
  /// kGrid: the lattice starts at the pallet's (-x, -y) corner (a palletiser's pattern); false =
  /// lattice offset at random (the offset is drawn either way).
  bool anchor_grid = false;
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// Builds the pallet: boxes of the lower layers first, then the top layer; every box lies fully
/// on the pallet's top surface (footprint inside it) and no two boxes of a layer overlap.
/// `top_layer_first` receives the index of the first top-layer box.
Scene make_layered_pallet(const LayeredPalletConfig& config, std::uint64_t seed,
                          int* top_layer_first = nullptr);

/// A box corner visible in a layer scan: the convex vertical edge of a top-layer box, cut by the
/// scan plane, with both adjacent faces facing the sensor.
struct TruthCorner {
  Vec2 position_sensor = Vec2::Zero();  ///< mm, sensor frame
  std::array<double, 2> side_rad{};     ///< directions (atan2, sensor frame) along each side
  /// Unoccluded length of each side from the corner inside the field of view and range (ideal
  /// geometry: central rays sampled every 1 mm along the side, up to the first hidden point).
  std::array<double, 2> visible_mm{};
  /// Length of each side from the corner that the scanner observes: up to the farthest
  /// observing beam (see `beams`) within visible_mm; 0 when no beam observes the side. This is
  /// the "seen" of the corner contract (both sides seen over at least 60 mm).
  std::array<double, 2> seen_mm{};
  /// Beams observing each side: the central ray hits the side within visible_mm, the beam
  /// returned, and every footprint sub-ray that hits something hits this box (no mixed pixel).
  std::array<int, 2> beams{};
  int box = -1;  ///< index into Scene::boxes
  double min_seen_mm() const { return std::min(seen_mm[0], seen_mm[1]); }
  int min_beams() const { return std::min(beams[0], beams[1]); }
};

/// Sensor placement of paper 001: outside pallet corner `corner` (0..3), `distance_mm` from it
/// along the corner's outward bisector, the beam axis x_s yawed by `yaw_offset_rad` from the
/// inward bisector (so y_s is at ~45 deg to the pallet sides), at height `height_mm` (world z).
Iso3 layer_sensor_pose(const Pallet& pallet, int corner, double distance_mm, double yaw_offset_rad,
                       double height_mm);

/// Truth corners of the boxes [first_box, end_box) cut by the scan plane, seen from
/// T_world_sensor within the scanner's field of view and range; occlusion by every present box
/// is taken into account. `returns`: the scan actually taken there (a beam without a return
/// observes nothing, e.g. a dropout); nullptr = every beam whose footprint returns energy
/// (LmsConfig::min_return_fraction) and whose range is within limits returns.
std::vector<TruthCorner> visible_corners(const Scene& scene, int first_box, int end_box,
                                         const Iso3& T_world_sensor, const LmsConfig& lms,
                                         const PolarScan* returns = nullptr);

/// One simulated layer scan with everything used to make it.
struct LayerScanSample {
  std::uint64_t seed = 0;  ///< per-sample seed (scene and noise)
  LayeredPalletConfig pallet;
  Scene scene;
  int top_layer_first = 0;  ///< boxes [top_layer_first, top_layer_end) form the scanned layer
  int top_layer_end = 0;
  bool background_wall = false;  ///< a wall behind the pallet (box index top_layer_end)
  int sensor_corner = 0;
  double sensor_distance_mm = 0.0;
  Iso3 T_world_sensor = Iso3::Identity();
  PolarScan scan;
  std::vector<TruthCorner> corners;
};

/// The evaluation set: box sizes, yaws, gaps, patterns and sensor distances vary per sample.
struct LayerScanSetConfig {
  std::uint64_t seed = 1;
  int count = 500;
  LmsConfig lms = LmsConfig::lms200_paper();
  Vec2 length_range_mm{220.0, 480.0};    ///< box L drawn uniformly (W and H relative to it)
  Vec2 distance_range_mm{250.0, 450.0};  ///< sensor distance from the pallet corner
  double yaw_offset_max_deg = 10.0;      ///< sensor yaw around the bisector
  /// Per-box yaw noise of grid layers (std dev, deg) drawn per sample in [0, this]: from neat
  /// layers to sloppy ones.
  double yaw_jitter_max_deg = 1.5;
  double scattered_fraction = 0.25;  ///< share of samples with LayerPattern::kScattered
  /// Share of samples with a wall behind the pallet (0.2-1.5 m behind it): its returns make
  /// mixed pixels at the layer's outline.
  double wall_fraction = 0.8;
};

/// Sample i depends only on (seed, i), not on count.
LayerScanSample simulate_layer_scan(const LayerScanSetConfig& config, int index);
std::vector<LayerScanSample> simulate_layer_scans(const LayerScanSetConfig& config);

/// True when size (any axis order) is within 5 mm of a box size used in papers 000/001
/// (350x250x150, 350x230x150, 273x215x70); the generator never draws those.
bool is_paper_box_size(const Vec3& size_mm);

}  // namespace depal::sim

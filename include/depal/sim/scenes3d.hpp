#pragma once
// Scene generators for the 3D mode: jumbled piles, neat layers with gaps and tightly packed
// layers of several box types, deterministic from a seed. Every box rests on the pallet or on
// other boxes and no two boxes interpenetrate (separating-axis test).
//
// Physical plausibility, as generated:
//   * untilted boxes rest on untilted supports (the pallet or boxes) with their centre of mass
//     above the supports' footprint (jumbled: inside one supporter's top face; layers: inside the
//     bounding rectangle of the supporting boxes);
//   * tilted boxes (jumbled only, a few degrees) rest with their lowest edge or corner on an
//     untilted support, their centre of mass above that support's top face; they are taken to be
//     propped by something the model leaves out (a crushed flap, a packing wedge). Nothing is
//     ever placed on a tilted box.

#include <cstdint>
#include <string_view>
#include <vector>

#include "depal/algorithms/box_model.hpp"
#include "depal/sim/scene.hpp"

namespace depal::sim {

enum class SceneKind { jumbled, neat, tight };

std::string_view to_string(SceneKind kind);
/// "jumbled", "neat" or "tight"; anything else throws std::invalid_argument.
SceneKind parse_scene_kind(std::string_view name);

struct SceneGenConfig {
  /// Box types; each box is one of them (chosen uniformly). size_mm = (x, y, z) of the box frame;
  /// an untilted box stands with its z axis up.
  std::vector<algo::BoxModel> models = default_models();
  Vec2 pallet_size_mm{1500.0, 700.0};     ///< paper 000: 1.5 m x about 0.7 m
  double pallet_base_height_mm = 1000.0;  ///< height of the pallet's top above the ground

  // Jumbled piles.
  int jumbled_box_count = 12;      ///< boxes attempted (fewer when no valid place is found)
  int attempts_per_box = 60;       ///< random placements tried per box
  double stack_probability = 0.4;  ///< chance to aim a box at the top of an existing box
  double tilt_probability = 0.25;  ///< chance that a box is tilted
  double min_tilt_deg = 2.0;       ///< tilt range about a random horizontal axis
  double max_tilt_deg = 8.0;
  double on_side_probability = 0.15;  ///< chance that a box lies on its x-z face (y axis up)
  double max_pile_height_mm = 700.0;  ///< no box reaches above this (world z)

  // Neat and tight layers.
  int layers = 2;                ///< layers stacked; each layer is one box type
  double neat_gap_min_mm = 5.0;  ///< neat: gaps between neighbouring boxes
  double neat_gap_max_mm = 30.0;
  double neat_yaw_jitter_deg = 1.0;  ///< neat: random yaw per box (dropped if it would collide)
  double tight_gap_min_mm = 1.0;     ///< tight: gaps between neighbouring boxes, no yaw jitter
  double tight_gap_max_mm = 3.0;
  double top_layer_removed_max = 0.4;  ///< up to this fraction of the top layer is missing

  /// Two models that are not the papers' boxes: "carton" 400 x 300 x 180 mm and
  /// "tray" 300 x 200 x 120 mm (all six face sizes distinct).
  static std::vector<algo::BoxModel> default_models();
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// The scene of the given kind; same config and seed, same scene.
Scene generate_scene(SceneKind kind, const SceneGenConfig& config, std::uint64_t seed);

/// Indices of what box `index` rests on: boxes (>= 0) and/or the pallet (kPalletHit), i.e. the
/// objects it would interpenetrate if lowered by tolerance_mm.
std::vector<int> supporters_of(const Scene& scene, int index, double tolerance_mm = 0.5);

/// True when one of the box's axes is vertical (within 1e-6 rad): it is not tilted.
bool is_untilted(const OrientedBox& box);

}  // namespace depal::sim

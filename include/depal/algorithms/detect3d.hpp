#pragma once
// The 3D mode of paper 000 end to end: organized cloud -> mixed-pixel removal -> scan-line edges
// on rows and columns -> connected components and robust 3D lines -> vertices -> hypotheses and
// verification -> grasp choice. Pure computation; every stage's counts and times are reported.
//
// Frames: the input cloud's frame ("cloud", mm). Internally everything runs in the detection
// frame: the cloud rotated so that `up` becomes +z (T_detect_cloud, a pure rotation). Boxes are
// returned in the cloud frame; lines and vertices stay in the detection frame (for overlays).

#include <optional>
#include <vector>

#include "depal/algorithms/box_refine.hpp"
#include "depal/algorithms/edge_lines.hpp"
#include "depal/algorithms/face_regions.hpp"
#include "depal/algorithms/grasp_choice.hpp"
#include "depal/algorithms/range_edges.hpp"
#include "depal/algorithms/range_filter.hpp"
#include "depal/algorithms/vertices.hpp"

namespace depal::algo {

struct Detect3dConfig {
  Vec3 up_cloud = Vec3::UnitZ();  ///< up (away from the pallet), cloud frame; normalised on use
  /// The sensor's rays in the cloud frame. Parallel rays (the default) are taken along -up
  /// whatever their direction field says.
  SensorRays rays_cloud;
  RangeFilterConfig filter;
  RangeEdgeConfig edges;  ///< its rays are set from rays_cloud
  EdgeLineConfig lines;
  VertexConfig vertices;
  /// > 0: each vertex's image position becomes the pixel (within this many pixels of the image
  /// lines' intersection) whose ray passes nearest to the 3D vertex. The image lines of a
  /// camera's dotted edges often stop short of the corner; the 3D lines meet at it.
  int vertex_pixel_window_px = 0;
  /// > 0 (with vertex_pixel_window_px): pixels whose point lies more than this many noise steps
  /// (resolution + random error of the edge config at the vertex's range) beyond the 3D vertex
  /// along their ray see a surface behind it and are not its image position. A corner's 3D
  /// vertex, extrapolated from two lines, may project a few pixels outside its own surface: into
  /// a structured-light shadow or onto the floor behind, whose pixel then lay nearest the ray.
  double vertex_pixel_behind_errors = 0.0;
  /// A second hypothesis source beside the vertices: planar face regions of the image.
  bool face_regions = true;
  FaceRegionConfig regions;
  RecognitionConfig recognition;
  /// After verification, each box's grasp pose refined from all its face's data (box_refine.hpp).
  bool refine = true;
  BoxRefineConfig refinement;
  GraspChoiceConfig grasp;

  /// Settings for the swept LMS (1 mm resolution, 5 mm random error).
  static Detect3dConfig sweep();
  /// Settings for a depth camera (range-dependent noise, central rays from the origin).
  static Detect3dConfig camera();
};

struct Detect3dTimings {  ///< milliseconds
  double rotate = 0, filter = 0, edges_rows = 0, edges_cols = 0, components = 0, lines = 0,
         vertices = 0, regions = 0, recognition = 0, refine = 0, total = 0;
};

struct Detect3dResult {
  std::vector<DetectedBox> boxes;  ///< cloud frame
  int chosen = -1;                 ///< index of the graspable box, -1 = none
  Iso3 T_detect_cloud = Iso3::Identity();
  OrganizedCloud cloud_detect;  ///< the filtered cloud in the detection frame
  EdgeMap edges;
  std::vector<EdgeLine> lines;        ///< detection frame
  std::vector<SceneVertex> vertices;  ///< detection frame
  /// Detection frame: the planar upward face regions measured (detect_boxes with
  /// config.face_regions), the second hypothesis source of recognition.
  std::vector<FaceRegion> regions;
  // Stage diagnostics.
  int valid_pixels = 0, mixed_removed = 0, spikes_removed = 0, isolated_removed = 0;
  int lines_scanned = 0, jump_pixels = 0, crease_pixels = 0;
  int components = 0, small_components = 0;
  int vertex_candidates = 0;
  RecognitionResult recognition;           ///< its boxes are moved into `boxes`
  std::vector<BoxRefinement> refinements;  ///< per box of `boxes` (empty when refine is off)
  Detect3dTimings timing;
};

/// The feature stages only (rotate, filter, edges, lines, vertices): `boxes` and `recognition`
/// stay empty. For measuring the features on clouds without box models (real data).
/// Throws std::invalid_argument for a cloud whose size does not match width x height or a zero
/// up vector.
Detect3dResult detect_features(const OrganizedCloud& cloud, const Detect3dConfig& config);

/// detect_features, then (when config.face_regions) the face regions, recognition and the grasp
/// choice. Throws like detect_features.
Detect3dResult detect_boxes(const OrganizedCloud& cloud, const ModelDatabase& db,
                            const Detect3dConfig& config);

}  // namespace depal::algo

#pragma once
// PLY output for result clouds and box meshes (view them with the input PCD in any viewer).
// Coordinates are written in metres as float, like PCD; vertex colours are optional.

#include <optional>
#include <string>
#include <vector>

#include "depal/geometry/box.hpp"
#include "depal/geometry/scan.hpp"
#include "depal/interfaces/image.hpp"

namespace depal::io {

enum class PlyEncoding { binary_little_endian, ascii };

struct PlyMesh {
  std::vector<Vec3> vertices_mm;
  std::vector<Rgb> colors;              ///< empty, or one per vertex
  std::vector<std::vector<int>> faces;  ///< polygons (>= 3 vertex indices, counter-clockwise seen
                                        ///< from outside)
};

/// Appends the cloud's valid points, in `color` when given.
void add_cloud(PlyMesh& mesh, const OrganizedCloud& cloud, std::optional<Rgb> color = std::nullopt);
/// Appends a box: its 8 corners and 6 outward-facing quads.
void add_box(PlyMesh& mesh, const OrientedBox& box, std::optional<Rgb> color = std::nullopt);

/// Throws std::invalid_argument for inconsistent meshes (colour count, face indices, face sizes).
std::string format_ply(const PlyMesh& mesh,
                       PlyEncoding encoding = PlyEncoding::binary_little_endian);
void write_ply(const std::string& path, const PlyMesh& mesh,
               PlyEncoding encoding = PlyEncoding::binary_little_endian);

}  // namespace depal::io

#include "depal/interfaces/ply.hpp"

#include <array>
#include <bit>
#include <charconv>
#include <cstring>
#include <stdexcept>

#include "depal/interfaces/text.hpp"

namespace depal::io {

static_assert(std::endian::native == std::endian::little,
              "binary_little_endian is written natively");

namespace {

// Corner index bit k set = +half along box axis k (OrientedBox::corners_world); each quad is
// counter-clockwise seen from outside: -x, +x, -y, +y, -z, +z.
constexpr std::array<std::array<int, 4>, 6> kBoxFaces{
    {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}}};

template <typename T>
void put(std::string& out, T v) {
  char b[sizeof v];
  std::memcpy(b, &v, sizeof v);
  out.append(b, sizeof v);
}

void put_text(std::string& out, float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void add_vertex(PlyMesh& mesh, const Vec3& p, const std::optional<Rgb>& color) {
  if (color && mesh.colors.size() != mesh.vertices_mm.size())
    throw std::invalid_argument("PLY: colour given for some vertices only");
  mesh.vertices_mm.push_back(p);
  if (color) mesh.colors.push_back(*color);
}

}  // namespace

void add_cloud(PlyMesh& mesh, const OrganizedCloud& cloud, std::optional<Rgb> color) {
  for (const Vec3& p : cloud.points_mm)
    if (p.allFinite()) add_vertex(mesh, p, color);
}

void add_box(PlyMesh& mesh, const OrientedBox& box, std::optional<Rgb> color) {
  const int base = static_cast<int>(mesh.vertices_mm.size());
  for (const Vec3& c : box.corners_world()) add_vertex(mesh, c, color);
  for (const auto& f : kBoxFaces)
    mesh.faces.push_back({base + f[0], base + f[1], base + f[2], base + f[3]});
}

std::string format_ply(const PlyMesh& mesh, PlyEncoding encoding) {
  const size_t n = mesh.vertices_mm.size();
  const bool colored = !mesh.colors.empty();
  if (colored && mesh.colors.size() != n)
    throw std::invalid_argument("PLY: colour count != vertex count");
  for (const auto& f : mesh.faces) {
    if (f.size() < 3 || f.size() > 255)
      throw std::invalid_argument("PLY: a face needs 3..255 vertices");
    for (int i : f)
      if (i < 0 || static_cast<size_t>(i) >= n)
        throw std::invalid_argument("PLY: face index out of range");
  }
  const bool ascii = encoding == PlyEncoding::ascii;
  std::string out = "ply\nformat ";
  out.append(ascii ? "ascii" : "binary_little_endian")
      .append(" 1.0\ncomment depal result, coordinates in metres\nelement vertex ")
      .append(std::to_string(n))
      .append("\nproperty float x\nproperty float y\nproperty float z\n");
  if (colored) out.append("property uchar red\nproperty uchar green\nproperty uchar blue\n");
  out.append("element face ")
      .append(std::to_string(mesh.faces.size()))
      .append("\nproperty list uchar int vertex_indices\nend_header\n");
  for (size_t i = 0; i < n; ++i) {
    const Vec3 m = mesh.vertices_mm[i] / 1000.0;
    const Rgb c = colored ? mesh.colors[i] : Rgb{};
    if (ascii) {
      for (int k = 0; k < 3; ++k) {
        if (k) out += ' ';
        put_text(out, static_cast<float>(m[k]));
      }
      if (colored)
        for (std::uint8_t v : {c.r, c.g, c.b}) out.append(" ").append(std::to_string(v));
      out += '\n';
    } else {
      for (int k = 0; k < 3; ++k) put(out, static_cast<float>(m[k]));
      if (colored) {
        put(out, c.r);
        put(out, c.g);
        put(out, c.b);
      }
    }
  }
  for (const auto& f : mesh.faces) {
    if (ascii) {
      out += std::to_string(f.size());
      for (int i : f) out.append(" ").append(std::to_string(i));
      out += '\n';
    } else {
      put(out, static_cast<std::uint8_t>(f.size()));
      for (int i : f) put(out, static_cast<std::int32_t>(i));
    }
  }
  return out;
}

void write_ply(const std::string& path, const PlyMesh& mesh, PlyEncoding encoding) {
  write_file_atomic(path, format_ply(mesh, encoding));
}

}  // namespace depal::io

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "depal/interfaces/ply.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {
namespace {

OrientedBox test_box() {
  OrientedBox b;
  b.T_world_box = Iso3(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));
  b.T_world_box.translation() = Vec3(100, -200, 300);
  b.size_mm = Vec3(400, 300, 200);
  return b;
}

TEST(Ply, BoxFacesPointOutward) {
  PlyMesh m;
  const OrientedBox box = test_box();
  add_box(m, box, Rgb{1, 2, 3});
  ASSERT_EQ(m.vertices_mm.size(), 8u);
  ASSERT_EQ(m.faces.size(), 6u);
  for (size_t f = 0; f < 6; ++f) {
    const auto& idx = m.faces[f];
    Vec3 n = Vec3::Zero(), c = Vec3::Zero();
    for (size_t i = 0; i < idx.size(); ++i) {  // Newell's normal: counter-clockwise -> outward
      n += m.vertices_mm[static_cast<size_t>(idx[i])].cross(
          m.vertices_mm[static_cast<size_t>(idx[(i + 1) % 4])]);
      c += m.vertices_mm[static_cast<size_t>(idx[i])] / 4.0;
    }
    const Vec3 axis = box.T_world_box.linear().col(static_cast<int>(f / 2)) * (f % 2 ? 1.0 : -1.0);
    EXPECT_GT(n.normalized().dot(axis), 1 - 1e-9) << f;
    EXPECT_NEAR((c - box.centre()).dot(axis), box.half()[static_cast<int>(f / 2)], 1e-9);
  }
}

TEST(Ply, AsciiIsExact) {
  PlyMesh m;
  OrganizedCloud c;
  c.width = 3;
  c.height = 1;
  c.points_mm = {Vec3(1000, -500, 250), Vec3::Constant(std::nan("")), Vec3(1, 2, 3)};
  add_cloud(m, c, Rgb{255, 0, 7});
  m.faces.push_back({0, 1, 0});
  EXPECT_EQ(format_ply(m, PlyEncoding::ascii),
            "ply\nformat ascii 1.0\ncomment depal result, coordinates in metres\nelement vertex 2\n"
            "property float x\nproperty float y\nproperty float z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "1 -0.5 0.25 255 0 7\n0.001 0.002 0.003 255 0 7\n3 0 1 0\n");
}

TEST(Ply, BinaryLayout) {
  PlyMesh m;
  add_box(m, test_box());
  const std::string s = format_ply(m);
  const std::string end = "end_header\n";
  const size_t body = s.find(end) + end.size();
  EXPECT_EQ(s.find("property uchar red"), std::string::npos);
  EXPECT_NE(s.find("format binary_little_endian 1.0\n"), std::string::npos);
  ASSERT_EQ(s.size(), body + 8 * 12 + 6 * (1 + 4 * 4));
  for (size_t i = 0; i < 8; ++i) {
    float xyz[3];
    std::memcpy(xyz, s.data() + body + 12 * i, 12);
    EXPECT_NEAR(xyz[0], m.vertices_mm[i].x() / 1000.0, 1e-6);
    EXPECT_NEAR(xyz[2], m.vertices_mm[i].z() / 1000.0, 1e-6);
  }
  const size_t faces = body + 96;
  EXPECT_EQ(static_cast<int>(s[faces]), 4);
  std::int32_t idx[4];
  std::memcpy(idx, s.data() + faces + 1, 16);
  EXPECT_EQ(std::vector<int>(idx, idx + 4), m.faces[0]);
  const auto dir =
      std::filesystem::temp_directory_path() / ("depal_ply_" + std::to_string(::getpid()));
  write_ply((dir / "b.ply").string(), m);
  EXPECT_EQ(read_file((dir / "b.ply").string()), s);
  std::filesystem::remove_all(dir);
}

TEST(Ply, RejectsInconsistentMeshes) {
  PlyMesh m;
  m.vertices_mm = {Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY()};
  m.faces = {{0, 1, 3}};
  EXPECT_THROW(format_ply(m), std::invalid_argument);
  m.faces = {{0, 1}};
  EXPECT_THROW(format_ply(m), std::invalid_argument);
  m.faces.clear();
  m.colors = {Rgb{}};
  EXPECT_THROW(format_ply(m), std::invalid_argument);
  PlyMesh mixed;
  add_box(mixed, test_box());
  EXPECT_THROW(add_box(mixed, test_box(), Rgb{}), std::invalid_argument);
}

}  // namespace
}  // namespace depal::io

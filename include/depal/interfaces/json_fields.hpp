#pragma once
// Typed access to JSON documents (CELL.json, SCENE.json, ...) with errors that name the file and
// the field path (e.g. "SCENE.json: boxes[2].size_mm: expected 3 numbers"), plus the common pose
// encoding {"position_mm": [x, y, z], "quaternion_wxyz": [w, x, y, z]}.

#include <nlohmann/json.hpp>
#include <string>

#include "depal/geometry/types.hpp"

namespace depal::io {

/// Parses JSON text; syntax errors become InputError with the file and line.
nlohmann::json parse_json(const std::string& text, const std::string& file);

/// A JSON object being read: rejects unknown keys on request so typos never pass silently.
class JsonReader {
 public:
  JsonReader(const nlohmann::json& j, std::string file, std::string path);

  bool has(const std::string& key) const;
  /// The field value, or InputError when missing.
  const nlohmann::json& at(const std::string& key) const;
  double number(const std::string& key) const;  ///< finite number
  double number_or(const std::string& key, double fallback) const;
  double positive_or(const std::string& key, double fallback) const;  ///< > 0
  Vec2 vec2_or(const std::string& key, const Vec2& fallback) const;
  Vec3 vec3(const std::string& key) const;
  Vec3 vec3_or(const std::string& key, const Vec3& fallback) const;
  Iso3 pose_or(const std::string& key, const Iso3& fallback) const;
  JsonReader object(const std::string& key) const;
  /// Throws InputError naming the first key not in `known`.
  void only(std::initializer_list<const char*> known) const;

  const std::string& file() const { return file_; }
  std::string path_of(const std::string& key) const;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  const nlohmann::json& j_;
  std::string file_;
  std::string path_;
};

/// Reads {"position_mm", "quaternion_wxyz"} at json (the value itself), errors naming path.
Iso3 pose_from_json(const nlohmann::json& j, const std::string& file, const std::string& path);
/// Fixed-size array of finite numbers.
Eigen::VectorXd numbers_from_json(const nlohmann::json& j, int count, const std::string& file,
                                  const std::string& path);

nlohmann::json pose_to_json(const Iso3& T);
nlohmann::json vec_to_json(const Vec3& v);

}  // namespace depal::io

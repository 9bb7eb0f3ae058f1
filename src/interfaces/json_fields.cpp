#include "depal/interfaces/json_fields.hpp"

#include <cmath>

#include "depal/geometry/pose.hpp"
#include "depal/interfaces/error.hpp"

namespace depal::io {

namespace {

std::string join_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

}  // namespace

nlohmann::json parse_json(const std::string& text, const std::string& file) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // byte offset -> line number for the message
    const size_t upto = std::min(e.byte, text.size());
    int line = 1;
    for (size_t i = 0; i + 1 < upto; ++i) line += text[i] == '\n';
    throw InputError(file, line, std::string("invalid JSON: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range.406 (a number too large for a double): nlohmann gives no position.
    throw InputError(file, 0, std::string("invalid JSON: ") + e.what());
  }
}

JsonReader::JsonReader(const nlohmann::json& j, std::string file, std::string path)
    : j_(j), file_(std::move(file)), path_(std::move(path)) {
  if (!j_.is_object())
    throw InputError(
        file_, 0, (path_.empty() ? std::string("document") : path_) + ": expected a JSON object");
}

std::string JsonReader::path_of(const std::string& key) const {
  return join_path(path_, key);
}

void JsonReader::fail(const std::string& key, const std::string& what) const {
  throw InputError(file_, 0, path_of(key) + ": " + what);
}

bool JsonReader::has(const std::string& key) const {
  return j_.contains(key);
}

const nlohmann::json& JsonReader::at(const std::string& key) const {
  if (!has(key)) fail(key, "missing");
  return j_.at(key);
}

double JsonReader::number(const std::string& key) const {
  const auto& v = at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>())) fail(key, "expected a finite number");
  return v.get<double>();
}

double JsonReader::number_or(const std::string& key, double fallback) const {
  return has(key) ? number(key) : fallback;
}

double JsonReader::positive_or(const std::string& key, double fallback) const {
  const double v = number_or(key, fallback);
  if (!(v > 0.0)) fail(key, "must be > 0");
  return v;
}

Vec2 JsonReader::vec2_or(const std::string& key, const Vec2& fallback) const {
  return has(key) ? Vec2(numbers_from_json(at(key), 2, file_, path_of(key))) : fallback;
}

Vec3 JsonReader::vec3(const std::string& key) const {
  return numbers_from_json(at(key), 3, file_, path_of(key));
}

Vec3 JsonReader::vec3_or(const std::string& key, const Vec3& fallback) const {
  return has(key) ? vec3(key) : fallback;
}

Iso3 JsonReader::pose_or(const std::string& key, const Iso3& fallback) const {
  return has(key) ? pose_from_json(at(key), file_, path_of(key)) : fallback;
}

JsonReader JsonReader::object(const std::string& key) const {
  return JsonReader(at(key), file_, path_of(key));
}

void JsonReader::only(std::initializer_list<const char*> known) const {
  for (const auto& [key, value] : j_.items()) {
    bool ok = false;
    for (const char* k : known) ok = ok || key == k;
    if (!ok) fail(key, "unknown field");
  }
}

Eigen::VectorXd numbers_from_json(const nlohmann::json& j, int count, const std::string& file,
                                  const std::string& path) {
  const std::string what = "expected an array of " + std::to_string(count) + " finite numbers";
  if (!j.is_array() || static_cast<int>(j.size()) != count)
    throw InputError(file, 0, path + ": " + what);
  Eigen::VectorXd v(count);
  for (int i = 0; i < count; ++i) {
    const auto& e = j[static_cast<size_t>(i)];
    if (!e.is_number() || !std::isfinite(e.get<double>()))
      throw InputError(file, 0, path + ": " + what);
    v(i) = e.get<double>();
  }
  return v;
}

Iso3 pose_from_json(const nlohmann::json& j, const std::string& file, const std::string& path) {
  const JsonReader r(j, file, path);
  r.only({"position_mm", "quaternion_wxyz"});
  const Vec3 p = r.vec3_or("position_mm", Vec3::Zero());
  Quat q = Quat::Identity();
  if (r.has("quaternion_wxyz")) {
    const Eigen::VectorXd v =
        numbers_from_json(r.at("quaternion_wxyz"), 4, file, r.path_of("quaternion_wxyz"));
    q = Quat(v(0), v(1), v(2), v(3));
    if (!is_valid_quaternion(q)) r.fail("quaternion_wxyz", "zero or invalid quaternion");
  }
  return make_pose(p, q);
}

nlohmann::json vec_to_json(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

nlohmann::json pose_to_json(const Iso3& T) {
  Quat q(T.linear());
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one canonical sign: w >= 0
  return {{"position_mm", vec_to_json(T.translation())},
          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

}  // namespace depal::io

#include "depal/interfaces/models_json.hpp"

#include <cmath>
#include <map>
#include <stdexcept>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/json_fields.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

namespace {

using nlohmann::json;

/// Where each element of the top-level "models" array starts, and the line of each of its keys.
/// nlohmann keeps no positions, so this walks the (already validated) text once, iteratively.
struct ModelLocation {
  int line = 0;
  std::map<std::string, int> key_lines;
};

std::vector<ModelLocation> locate_models(std::string_view text) {
  enum Role { kTop, kModels, kModel, kOther };
  struct Frame {
    bool object;
    Role role;
    bool expect_key;
    std::string key;
  };
  std::vector<Frame> stack;
  std::vector<ModelLocation> out;
  int line = 1;
  const auto value_role = [&]() {
    if (stack.empty()) return kTop;
    const Frame& f = stack.back();
    if (f.role == kTop && f.object && f.key == "models") return kModels;
    if (f.role == kModels && !f.object) return kModel;
    return kOther;
  };
  size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (c == '\n' || c == ' ' || c == '\t' || c == '\r' || c == ':' || c == ',') {
      if (c == ',' && !stack.empty() && stack.back().object) stack.back().expect_key = true;
      ++i;
      continue;
    }
    if (c == '}' || c == ']') {
      if (!stack.empty()) stack.pop_back();
      ++i;
      continue;
    }
    const bool is_key =
        c == '"' && !stack.empty() && stack.back().object && stack.back().expect_key;
    if (!is_key && value_role() == kModel) out.push_back({line, {}});
    if (c == '"') {
      const size_t start = ++i;
      while (i < text.size() && text[i] != '"') i += text[i] == '\\' ? 2 : 1;
      const std::string s(text.substr(start, std::min(i, text.size()) - start));
      ++i;
      if (is_key) {
        stack.back().key = s;
        stack.back().expect_key = false;
        if (stack.back().role == kModel && !out.empty()) out.back().key_lines[s] = line;
      }
    } else if (c == '{' || c == '[') {
      const Role role = value_role();
      if (role == kModels) out.clear();  // a repeated "models" key: nlohmann keeps the last one
      stack.push_back({c == '{', role, c == '{', ""});
      ++i;
    } else {  // number or literal
      while (i < text.size() &&
             std::string_view(",]} \t\r\n").find(text[i]) == std::string_view::npos)
        ++i;
    }
  }
  return out;
}

class ModelsReader {
 public:
  ModelsReader(std::string_view text, const std::string& name) : text_(text), name_(name) {}

  std::vector<algo::BoxModel> read() {
    const json j = parse_json(std::string(text_), name_);
    if (!j.is_object()) fail(1, "top level must be an object {\"models\": [...]}");
    for (const auto& [key, v] : j.items())
      if (key != "models")
        fail(1, "unknown top-level key '" + key + "' (expected only \"models\")");
    if (!j.contains("models")) fail(1, "missing \"models\" array");
    const json& models = j["models"];
    if (!models.is_array()) fail(1, "\"models\" must be an array");
    if (models.empty()) fail(1, "\"models\" is empty (at least one box model is needed)");
    std::vector<algo::BoxModel> out;
    for (size_t k = 0; k < models.size(); ++k) out.push_back(model(models[k], k, out));
    return out;
  }

 private:
  [[noreturn]] void fail(int line, const std::string& what) const {
    throw InputError(name_, line, what);
  }

  int line_of(size_t index, const char* key) {
    if (locations_.empty()) locations_ = locate_models(text_);
    if (index >= locations_.size()) return 0;
    const auto& loc = locations_[index];
    if (key) {
      const auto it = loc.key_lines.find(key);
      if (it != loc.key_lines.end()) return it->second;
    }
    return loc.line;
  }

  algo::BoxModel model(const json& m, size_t k, const std::vector<algo::BoxModel>& before) {
    std::string where = "models[" + std::to_string(k) + "]";
    if (!m.is_object())
      fail(line_of(k, nullptr), where + " must be an object {\"name\", \"size_mm\"}");
    for (const auto& [key, v] : m.items())
      if (key != "name" && key != "size_mm")
        fail(line_of(k, key.c_str()),
             where + ": unknown key '" + key + "' (expected \"name\", \"size_mm\")");
    algo::BoxModel out;
    if (!m.contains("name")) fail(line_of(k, nullptr), where + ": missing \"name\"");
    const json& name = m["name"];
    if (!name.is_string() || name.get<std::string>().empty() ||
        trim(name.get<std::string>()).empty())
      fail(line_of(k, "name"), where + ": \"name\" must be a non-empty string");
    out.name = name.get<std::string>();
    where += " ('" + out.name + "')";
    for (size_t i = 0; i < before.size(); ++i)
      if (before[i].name == out.name)
        fail(line_of(k, "name"),
             where + ": duplicate name (also models[" + std::to_string(i) + "])");
    if (!m.contains("size_mm")) fail(line_of(k, nullptr), where + ": missing \"size_mm\"");
    const json& size = m["size_mm"];
    if (!size.is_array() || size.size() != 3)
      fail(line_of(k, "size_mm"),
           where + ": \"size_mm\" must be an array of 3 numbers [length, width, height]" +
               (size.is_array() ? ", got " + std::to_string(size.size()) : ""));
    for (int a = 0; a < 3; ++a) {
      const json& v = size[static_cast<size_t>(a)];
      if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() <= 0)
        fail(line_of(k, "size_mm"),
             where + ": size_mm[" + std::to_string(a) + "] must be a number > 0, got " + v.dump());
      out.size_mm[a] = v.get<double>();
    }
    return out;
  }

  std::string_view text_;
  const std::string& name_;
  std::vector<ModelLocation> locations_;
};

}  // namespace

std::vector<algo::BoxModel> parse_models_json(std::string_view text, const std::string& name) {
  return ModelsReader(text, name).read();
}

std::vector<algo::BoxModel> read_models_json(const std::string& path) {
  return parse_models_json(read_file(path), path);
}

std::string format_models_json(const std::vector<algo::BoxModel>& models) {
  if (models.empty()) throw std::invalid_argument("format_models_json: no models");
  json list = json::array();
  for (size_t k = 0; k < models.size(); ++k) {
    const algo::BoxModel& m = models[k];
    if (trim(m.name).empty() || !m.size_mm.allFinite() || (m.size_mm.array() <= 0).any())
      throw std::invalid_argument("format_models_json: model " + std::to_string(k) +
                                  " needs a name and sizes > 0");
    for (size_t i = 0; i < k; ++i)
      if (models[i].name == m.name)
        throw std::invalid_argument("format_models_json: duplicate name '" + m.name + "'");
    list.push_back({{"name", m.name}, {"size_mm", {m.size_mm.x(), m.size_mm.y(), m.size_mm.z()}}});
  }
  return json{{"models", list}}.dump(2) + "\n";
}

void write_models_json(const std::string& path, const std::vector<algo::BoxModel>& models) {
  write_file_atomic(path, format_models_json(models));
}

}  // namespace depal::io

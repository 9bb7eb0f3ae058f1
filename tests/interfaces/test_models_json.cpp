#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/models_json.hpp"

namespace depal::io {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_models_json(text, "MODELS.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ModelsJson, ParsesModels) {
  const auto m = parse_models_json(
      R"({"models": [{"name": "crate", "size_mm": [600, 400, 300]},
                     {"size_mm": [250.5, 1e2, 80], "name": "small"}]})",
      "MODELS.json");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].name, "crate");
  EXPECT_EQ(m[0].size_mm, Vec3(600, 400, 300));
  EXPECT_EQ(m[1].name, "small");
  EXPECT_EQ(m[1].size_mm, Vec3(250.5, 100, 80));
}

TEST(ModelsJson, RoundTripIsExact) {
  const std::vector<algo::BoxModel> models{{"a", Vec3(0.1 + 0.2, 1.0 / 3.0, 512)},
                                           {"b \"quoted\" ü", Vec3(1e-3, 4e4, 7)}};
  const auto back = parse_models_json(format_models_json(models), "m");
  ASSERT_EQ(back.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].name, models[i].name);
    EXPECT_EQ(back[i].size_mm, models[i].size_mm);  // bit-exact
  }
  const auto dir =
      std::filesystem::temp_directory_path() / ("depal_models_" + std::to_string(::getpid()));
  write_models_json((dir / "models.json").string(), models);
  EXPECT_EQ(read_models_json((dir / "models.json").string())[1].name, models[1].name);
  std::filesystem::remove_all(dir);
  EXPECT_THROW(format_models_json({}), std::invalid_argument);
  EXPECT_THROW(format_models_json({{"a", Vec3(1, 0, 1)}}), std::invalid_argument);
  EXPECT_THROW(format_models_json({{"a", Vec3(1, 1, 1)}, {"a", Vec3(2, 2, 2)}}),
               std::invalid_argument);
}

TEST(ModelsJson, SyntaxErrorsGiveTheLine) {
  EXPECT_EQ(error_of("").rfind("MODELS.json:1: invalid JSON", 0), 0u);
  const std::string e =
      error_of("{\"models\": [\n  {\"name\": \"a\",\n   \"size_mm\": [1, 2, 3]\n  ,\n]}");
  EXPECT_EQ(e.rfind("MODELS.json:5: invalid JSON", 0), 0u) << e;
  EXPECT_NE(e.find("syntax error while parsing object key"), std::string::npos) << e;
  // A number beyond double range is nlohmann's out_of_range, not a parse_error: still bad input.
  const std::string big = error_of(R"({"models": [{"name": "a", "size_mm": [1e400, 1, 1]}]})");
  EXPECT_EQ(big.rfind("MODELS.json: invalid JSON: ", 0), 0u) << big;
  EXPECT_NE(big.find("number overflow"), std::string::npos) << big;
  const std::string t = error_of("{\"models\": [\n{\"name\": \"a\"");
  EXPECT_EQ(t.rfind("MODELS.json:2: ", 0), 0u) << t;
}

TEST(ModelsJson, SemanticErrorsGiveModelAndLine) {
  const auto err = [](const std::string& body) {
    return error_of("{\"models\": [\n" + body + "\n]}");
  };
  const std::string ok = R"({"name": "a", "size_mm": [1, 2, 3]})";
  EXPECT_EQ(error_of("[]"), "MODELS.json:1: top level must be an object {\"models\": [...]}");
  EXPECT_EQ(error_of("{}"), "MODELS.json:1: missing \"models\" array");
  EXPECT_EQ(error_of(R"({"models": [], "x": 1})"),
            "MODELS.json:1: unknown top-level key 'x' (expected only \"models\")");
  EXPECT_EQ(error_of(R"({"models": {}})"), "MODELS.json:1: \"models\" must be an array");
  EXPECT_EQ(error_of(R"({"models": []})"),
            "MODELS.json:1: \"models\" is empty (at least one box model is needed)");
  EXPECT_EQ(err(ok + ",\n7"), "MODELS.json:3: models[1] must be an object {\"name\", \"size_mm\"}");
  EXPECT_EQ(err(ok + ",\n{\"size_mm\": [1, 2, 3]}"), "MODELS.json:3: models[1]: missing \"name\"");
  EXPECT_EQ(err(ok + ",\n{\"name\": \"\",\n \"size_mm\": [1, 2, 3]}"),
            "MODELS.json:3: models[1]: \"name\" must be a non-empty string");
  EXPECT_EQ(err(ok + ",\n{\"name\": 5, \"size_mm\": [1, 2, 3]}"),
            "MODELS.json:3: models[1]: \"name\" must be a non-empty string");
  EXPECT_EQ(err(ok + ",\n{\"name\": \"b\"}"),
            "MODELS.json:3: models[1] ('b'): missing \"size_mm\"");
  EXPECT_EQ(err(ok + ",\n{\"name\": \"b\",\n \"size_mm\": [1, 2]}"),
            "MODELS.json:4: models[1] ('b'): \"size_mm\" must be an array of 3 numbers [length, "
            "width, height], got 2");
  EXPECT_EQ(err(ok + ",\n{\"name\": \"b\",\n \"size_mm\": 3}"),
            "MODELS.json:4: models[1] ('b'): \"size_mm\" must be an array of 3 numbers [length, "
            "width, height]");
  EXPECT_EQ(err(ok + ",\n{\"name\": \"b\",\n\n \"size_mm\": [1, 0, 3]}"),
            "MODELS.json:5: models[1] ('b'): size_mm[1] must be a number > 0, got 0");
  EXPECT_EQ(err(ok + ",\n{\"name\": \"b\", \"size_mm\": [1, 2, \"3\"]}"),
            "MODELS.json:3: models[1] ('b'): size_mm[2] must be a number > 0, got \"3\"");
  EXPECT_EQ(err(ok + ",\n{\"name\": \"b\", \"size_mm\": [-1, 2, 3]}"),
            "MODELS.json:3: models[1] ('b'): size_mm[0] must be a number > 0, got -1");
  EXPECT_EQ(err(ok + ",\n" + ok),
            "MODELS.json:3: models[1] ('a'): duplicate name (also models[0])");
  EXPECT_EQ(err(ok + ",\n{\"name\": \"b\", \"size_mm\": [1, 2, 3],\n \"mass\": 2}"),
            "MODELS.json:4: models[1]: unknown key 'mass' (expected \"name\", \"size_mm\")");
  // Nested values and strings with brackets do not confuse the line finder.
  EXPECT_EQ(err(R"({"name": "[{,", "size_mm": [1, 2, 3]},)" + std::string("\n\"x\",\n") + ok),
            "MODELS.json:3: models[1] must be an object {\"name\", \"size_mm\"}");
  EXPECT_EQ(err(R"({"name": "q\"}]", "size_mm": [[1], 2, 3]})"),
            "MODELS.json:2: models[0] ('q\"}]'): size_mm[0] must be a number > 0, got [1]");
}

}  // namespace
}  // namespace depal::io

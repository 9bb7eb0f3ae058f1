#pragma once
// MODELS.json, the box model database file:
//   {"models": [{"name": "crate", "size_mm": [length, width, height]}, ...]}
// Names are non-empty and unique, sizes finite and > 0 (mm). Every bad input is an InputError
// naming the file, the line and, for a bad model, its index and name.

#include <string>
#include <string_view>
#include <vector>

#include "depal/algorithms/box_model.hpp"

namespace depal::io {

/// Parses MODELS.json content; `name` is used in error messages.
std::vector<algo::BoxModel> parse_models_json(std::string_view text, const std::string& name);
std::vector<algo::BoxModel> read_models_json(const std::string& path);

/// The models as MODELS.json text (sizes with enough digits to read back the same doubles).
/// Throws std::invalid_argument for models that the reader would reject.
std::string format_models_json(const std::vector<algo::BoxModel>& models);
void write_models_json(const std::string& path, const std::vector<algo::BoxModel>& models);

}  // namespace depal::io

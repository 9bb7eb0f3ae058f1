#pragma once
// JSON parsing shared by the file readers: syntax errors become InputErrors with the line.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace depal::io {

/// Parses JSON text; a syntax error throws InputError(name, line, "<what nlohmann says> (column
/// c)").
nlohmann::json parse_json(std::string_view text, const std::string& name);

/// The 1-based line of a byte offset (0-based) in text; offsets past the end give the last line.
int line_of_offset(std::string_view text, std::size_t offset);

}  // namespace depal::io

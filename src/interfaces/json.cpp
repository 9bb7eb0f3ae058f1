#include "depal/interfaces/json.hpp"

#include <algorithm>
#include <cctype>

#include "depal/interfaces/error.hpp"

namespace depal::io {

int line_of_offset(std::string_view text, std::size_t offset) {
  const std::string_view before = text.substr(0, std::min(offset, text.size()));
  return 1 + static_cast<int>(std::count(before.begin(), before.end(), '\n'));
}

nlohmann::json parse_json(std::string_view text, const std::string& name) {
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the 1-based index of the last character read (size + 1 at the end of input).
    const std::size_t offset = e.byte > 0 ? e.byte - 1 : 0;
    const std::string_view before = text.substr(0, std::min(offset, text.size()));
    const std::size_t nl = before.rfind('\n');
    const std::size_t column =
        nl == std::string_view::npos ? before.size() + 1 : before.size() - nl;
    // Drop nlohmann's "[json.exception.parse_error.N] parse error at line L, column C: " prefix.
    std::string what = e.what();
    const std::size_t colon = what.find(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
    if (text.empty() || std::all_of(text.begin(), text.end(), [](char c) {
          return std::isspace(static_cast<unsigned char>(c));
        }))
      what = "empty file (expected JSON)";
    throw InputError(name, line_of_offset(text, offset),
                     what + " (column " + std::to_string(column) + ")");
  }
}

}  // namespace depal::io

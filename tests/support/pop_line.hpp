#pragma once
// Takes the first complete line (without its '\n') out of a receive buffer.

#include <optional>
#include <string>

namespace depal::test {

inline std::optional<std::string> pop_line(std::string& buffer) {
  const size_t nl = buffer.find('\n');
  if (nl == std::string::npos) return std::nullopt;
  std::string line = buffer.substr(0, nl);
  buffer.erase(0, nl + 1);
  return line;
}

}  // namespace depal::test

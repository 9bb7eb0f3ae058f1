#include "depal/interfaces/csv.hpp"

#include <istream>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

void for_each_csv_record(
    std::istream& in, const std::string& name, std::string_view header,
    const std::function<void(int line_no, const std::vector<std::string_view>& fields)>& record) {
  const size_t field_count = split(header, ',').size();
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view t = trim(line);
    if (!header_seen) {
      if (t != header)
        throw InputError(
            name, line_no,
            "expected header '" + std::string(header) + "', got '" + std::string(t) + "'");
      header_seen = true;
      continue;
    }
    if (t.empty()) continue;  // a blank line (e.g. trailing) carries no record
    const auto fields = split(t, ',');
    if (fields.size() != field_count)
      throw InputError(name, line_no,
                       "expected " + std::to_string(field_count) + " fields (" +
                           std::string(header) + "), got " + std::to_string(fields.size()));
    record(line_no, fields);
  }
  if (!header_seen)
    throw InputError(name, 0, "empty file (expected header '" + std::string(header) + "')");
}

}  // namespace depal::io

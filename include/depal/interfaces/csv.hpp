#pragma once
// The line loop shared by the CSV readers (SCAN.csv, PAIRS.csv): exact header on the first line,
// blank lines skipped, a fixed field count per record, errors naming the file and line.

#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace depal::io {

/// Calls record(line_no, fields) for every non-blank line after the header. Throws InputError for
/// a missing or wrong header or a wrong field count; record may throw InputError itself.
void for_each_csv_record(
    std::istream& in, const std::string& name, std::string_view header,
    const std::function<void(int line_no, const std::vector<std::string_view>& fields)>& record);

}  // namespace depal::io

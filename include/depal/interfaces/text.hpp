#pragma once
// Small text and file helpers shared by the readers and writers.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace depal::io {

/// Splits on a single-character delimiter, keeping empty fields.
std::vector<std::string_view> split(std::string_view s, char delim);
std::string_view trim(std::string_view s);

/// Strict number parse of the whole (trimmed) field: no trailing junk; accepts nan/inf.
std::optional<double> parse_double(std::string_view s);
std::optional<long long> parse_int(std::string_view s);

/// Reads a whole file; throws InputError when it cannot be opened.
std::string read_file(const std::string& path);
/// Writes via a uniquely named temporary file in the same folder and rename(), so readers never
/// see a partial file and a killed process loses nothing that was already saved (the old or the
/// new content survives, never a mix). No fsync: bulk outputs write thousands of files, and the
/// state that must survive a power cut (the robot server's pick log) lives in SQLite. Creates
/// parent folders; on failure removes the temporary and throws std::runtime_error naming the file
/// and the system's reason.
void write_file_atomic(const std::string& path, std::string_view content);

}  // namespace depal::io

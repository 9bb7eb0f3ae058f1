// depal convert: recorded scanner data (CARMEN logs, SICK telegram captures) -> SCAN.csv files
// plus scans.json with every scan's header fields.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "command.hpp"
#include "depal/interfaces/carmen.hpp"
#include "depal/interfaces/cola.hpp"
#include "depal/interfaces/error.hpp"
#include "depal/interfaces/scan_csv.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::cli {

namespace {

struct Converted {
  std::vector<PolarScan> scans;
  std::vector<nlohmann::json> headers;  ///< one per scan
  nlohmann::json summary;               ///< format-specific counts (skipped messages/frames, ...)
};

Converted convert_carmen(const std::string& path) {
  io::CarmenLog log = io::read_carmen_log(path);
  Converted c;
  for (io::CarmenScan& s : log.scans) {
    c.headers.push_back(io::carmen_header_json(s));
    c.scans.push_back(std::move(s.scan));
  }
  c.summary = {{"lines", log.line_count}, {"skipped_messages", log.skipped_messages}};
  return c;
}

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Skipped frames are reported on stderr (first few in full) and counted in scans.json.
void warn_skipped(const std::string& in, const std::vector<io::sick::FrameIssue>& skipped) {
  if (skipped.empty()) return;
  std::cerr << "depal convert: warning: " << skipped.size() << " frame(s) of " << in
            << " skipped\n";
  constexpr std::size_t kShown = 10;
  for (std::size_t i = 0; i < std::min(skipped.size(), kShown); ++i)
    std::cerr << "  at byte " << skipped[i].offset << ": " << skipped[i].reason << "\n";
  if (skipped.size() > kShown) std::cerr << "  ...\n";
}

Converted convert_cola(const std::string& path, bool binary) {
  const std::string bytes = io::read_file(path);
  const io::sick::ColaDecodeResult r =
      binary ? io::sick::decode_cola_b(bytes_of(bytes)) : io::sick::decode_cola_a(bytes_of(bytes));
  if (r.scans.empty() && r.other_telegrams.empty())
    throw io::InputError(path, 0,
                         std::string("no CoLa-") + (binary ? "B" : "A") + " telegram found (" +
                             std::to_string(r.skipped.size()) + " damaged frames, " +
                             std::to_string(r.garbage_bytes) + " bytes outside frames)");
  warn_skipped(path, r.skipped);
  Converted c;
  for (std::size_t i = 0; i < r.scans.size(); ++i) {
    nlohmann::json h = io::sick::lmd_header_json(r.scans[i]);
    // A retransmitted copy (same counters, same values) is kept but marked.
    const auto* d = r.scans[i].first_distance();
    const auto* prev = i > 0 ? r.scans[i - 1].first_distance() : nullptr;
    h["repeat_of_previous"] = prev && d &&
                              c.headers.back().at("scan_counter") == h.at("scan_counter") &&
                              c.headers.back().at("telegram_counter") == h.at("telegram_counter") &&
                              prev->values == d->values;
    h["byte_offset"] = r.scan_offsets[i];
    c.headers.push_back(std::move(h));
    c.scans.push_back(io::sick::to_polar_scan(r.scans[i]));
  }
  nlohmann::json skipped = nlohmann::json::array();
  for (const auto& s : r.skipped)
    skipped.push_back({{"byte_offset", s.offset}, {"reason", s.reason}});
  c.summary = {{"other_telegrams", r.other_telegrams},
               {"skipped_frames", skipped.size()},
               {"skipped", skipped},
               {"garbage_bytes", r.garbage_bytes}};
  return c;
}

std::string scan_file_name(size_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "scan_%04zu.csv", index);
  return buf;
}

int run_convert(const std::string& format, const std::string& in, const std::string& out_dir) {
  Converted c;
  if (format == "carmen") {
    c = convert_carmen(in);
  } else if (format == "cola-b" || format == "cola-a") {
    c = convert_cola(in, format == "cola-b");
  } else {
    throw std::invalid_argument("unknown --format '" + format + "'");
  }
  nlohmann::json scans = nlohmann::json::array();
  for (size_t i = 0; i < c.scans.size(); ++i) {
    const std::string file = scan_file_name(i);
    io::write_scan_csv(out_dir + "/" + file, c.scans[i]);
    nlohmann::json h = c.headers[i];
    h["index"] = i;
    h["file"] = file;
    scans.push_back(std::move(h));
  }
  nlohmann::json doc = {{"format", format},
                        {"source", in},
                        {"scan_count", c.scans.size()},
                        {"summary", c.summary},
                        {"scans", std::move(scans)}};
  io::write_file_atomic(out_dir + "/scans.json", doc.dump(2) + "\n");
  std::cerr << "depal convert: " << c.scans.size() << " scans from " << in << " -> " << out_dir
            << "\n";
  return kExitOk;
}

const bool registered = register_command(
    "convert", "Convert recorded scanner data (CARMEN log, SICK telegrams) to SCAN.csv files",
    [](CLI::App& app) {
      auto format = std::make_shared<std::string>();
      auto in = std::make_shared<std::string>();
      auto out_dir = std::make_shared<std::string>();
      app.add_option("--format", *format, "Input format")
          ->required()
          ->check(CLI::IsMember({"carmen", "cola-b", "cola-a"}));
      app.add_option("--in", *in, "Input file")->required();
      app.add_option("--out-dir", *out_dir, "Output folder for scan_NNNN.csv and scans.json")
          ->required();
      return [=] { return run_convert(*format, *in, *out_dir); };
    });

}  // namespace

}  // namespace depal::cli

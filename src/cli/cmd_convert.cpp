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
#include "depal/interfaces/lms2xx.hpp"
#include "depal/interfaces/pcap_json.hpp"
#include "depal/interfaces/text.hpp"
#include "scan_export.hpp"

namespace depal::cli {

namespace {

ScanSet convert_carmen(const std::string& path) {
  io::CarmenLog log = io::read_carmen_log(path);
  ScanSet c;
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

nlohmann::json skipped_json(const std::vector<io::sick::FrameIssue>& skipped) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& s : skipped) j.push_back({{"byte_offset", s.offset}, {"reason", s.reason}});
  return j;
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

// `bytes` is the scanner's byte stream (raw capture, or the payloads of a JSON capture).
ScanSet convert_cola(const std::string& path, std::span<const std::uint8_t> bytes, bool binary) {
  const io::sick::ColaDecodeResult r =
      binary ? io::sick::decode_cola_b(bytes) : io::sick::decode_cola_a(bytes);
  if (r.scans.empty() && r.other_telegrams.empty())
    throw io::InputError(path, 0,
                         std::string("no CoLa-") + (binary ? "B" : "A") + " telegram found (" +
                             std::to_string(r.skipped.size()) + " damaged frames, " +
                             std::to_string(r.garbage_bytes) + " bytes outside frames)");
  warn_skipped(path, r.skipped);
  if (r.scans.empty())
    std::cerr << "depal convert: warning: no LMDscandata telegram in " << path << "\n";
  ScanSet c;
  std::vector<io::sick::FrameIssue> unusable;  // parsed, but no scan line to write
  const io::sick::LmdScanData* last = nullptr;
  for (std::size_t i = 0; i < r.scans.size(); ++i) {
    const io::sick::LmdScanData& s = r.scans[i];
    const auto* d = s.first_distance();
    if (!d || (d->angular_step == 0 && d->values.size() > 1)) {
      unusable.push_back({r.scan_offsets[i], d ? "angular step 0" : "no distance channel"});
      continue;
    }
    nlohmann::json h = io::sick::lmd_header_json(s);
    // A retransmitted copy (same counters, same values) is kept but marked.
    h["repeat_of_previous"] = last && last->scan_counter == s.scan_counter &&
                              last->telegram_counter == s.telegram_counter &&
                              last->first_distance()->values == d->values;
    last = &s;
    h["byte_offset"] = r.scan_offsets[i];
    c.headers.push_back(std::move(h));
    c.scans.push_back(io::sick::to_polar_scan(r.scans[i]));
  }
  if (!unusable.empty()) {
    std::cerr << "depal convert: warning: " << unusable.size()
              << " LMDscandata telegram(s) without a usable distance channel skipped\n";
  }
  c.summary = {{"other_telegrams", r.other_telegrams},
               {"skipped_frames", r.skipped.size()},
               {"skipped", skipped_json(r.skipped)},
               {"unusable_scans", skipped_json(unusable)},
               {"garbage_bytes", r.garbage_bytes}};
  return c;
}

ScanSet convert_lms2xx(const std::string& path, const io::sick::Lms2xxConfig& config) {
  const std::string bytes = io::read_file(path);
  const io::sick::Lms2xxDecodeResult r = io::sick::decode_lms2xx(bytes_of(bytes));
  if (r.scans.empty() && r.other_telegrams.empty())
    throw io::InputError(path, 0,
                         "no LMS2xx telegram with a valid CRC found (" +
                             std::to_string(r.skipped.size()) + " damaged)");
  warn_skipped(path, r.skipped);
  ScanSet c;
  for (std::size_t i = 0; i < r.scans.size(); ++i) {
    nlohmann::json h = io::sick::lms2xx_header_json(r.scans[i]);
    h["byte_offset"] = r.scan_offsets[i];
    c.scans.push_back(io::sick::to_polar_scan(r.scans[i], config));
    h["start_angle_deg"] =
        rad2deg(c.scans.back().beams.empty() ? 0.0 : c.scans.back().beams[0].angle_rad);
    c.headers.push_back(std::move(h));
  }
  nlohmann::json others = nlohmann::json::object();
  for (const auto& [cmd, n] : r.other_telegrams) {
    char name[8];
    std::snprintf(name, sizeof name, "0x%02X", cmd);
    others[name] = n;
  }
  c.summary = {{"other_telegrams", others},
               {"skipped_frames", r.skipped.size()},
               {"skipped", skipped_json(r.skipped)},
               {"garbage_bytes", r.garbage_bytes},
               {"distance_bits", config.distance_bits}};
  return c;
}

int run_convert(const std::string& format, const std::string& in, const std::string& out_dir,
                const io::sick::Lms2xxConfig& lms2xx) {
  ScanSet c;
  if (format == "carmen") {
    c = convert_carmen(in);
  } else if (format == "cola-b" || format == "cola-a") {
    const std::string bytes = io::read_file(in);
    c = convert_cola(in, bytes_of(bytes), format == "cola-b");
  } else if (format == "pcap-json") {
    const io::sick::PcapJsonPayloads cap = io::sick::parse_pcap_json(io::read_file(in), in);
    // CoLa-B frames start with 02 02 02 02; CoLa-A ones with a single STX.
    const auto& b = cap.bytes;
    const bool binary = b.size() >= 4 && b[0] == 2 && b[1] == 2 && b[2] == 2 && b[3] == 2;
    c = convert_cola(in, b, binary);
    c.summary["dialect"] = binary ? "cola-b" : "cola-a";
    c.summary["packets"] = cap.packets;
  } else if (format == "lms2xx") {
    c = convert_lms2xx(in, lms2xx);
  } else {
    throw std::invalid_argument("unknown --format '" + format + "'");
  }
  write_scan_set(out_dir, format, in, c);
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
          ->check(CLI::IsMember({"carmen", "cola-b", "cola-a", "lms2xx", "pcap-json"}));
      app.add_option("--in", *in, "Input file")->required();
      app.add_option("--out-dir", *out_dir, "Output folder for scan_NNNN.csv and scans.json")
          ->required();
      auto lms = std::make_shared<io::sick::Lms2xxConfig>();
      auto start = std::make_shared<double>(0.0);
      auto step = std::make_shared<double>(0.0);
      app.add_option("--distance-bits", lms->distance_bits,
                     "lms2xx: bits of each value holding the distance (13 = 8/80 m modes, 14, 15, "
                     "16 = 32 m immediate)")
          ->check(CLI::Range(13, 16));
      auto* o_start = app.add_option("--start-deg", *start,
                                     "lms2xx: angle of the first beam (default: from the count, "
                                     "centred on the x axis)");
      auto* o_step = app.add_option("--step-deg", *step, "lms2xx: angular step");
      o_start->needs(o_step);
      o_step->needs(o_start);
      return [=] {
        io::sick::Lms2xxConfig config = *lms;
        if (o_start->count()) {
          config.start_angle_deg = *start;
          config.step_deg = *step;
        }
        return run_convert(*format, *in, *out_dir, config);
      };
    });

}  // namespace

}  // namespace depal::cli

// depal convert: recorded scanner data (CARMEN logs, SICK telegram captures) -> SCAN.csv files
// plus scans.json with every scan's header fields.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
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

std::string fmt_deg(double deg) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", deg);
  return buf;
}

// What went into SCAN.csv, said once per distinct field: which distance channel (of which), how
// many beams over which angles.
std::string describe_fields(const std::vector<const io::sick::LmdScanData*>& scans) {
  std::map<std::string, int> fields;
  for (const auto* s : scans) {
    const io::sick::LmdChannel& d = *s->first_distance();
    std::string all;
    for (const auto* list : {&s->channels16, &s->channels8})
      for (const io::sick::LmdChannel& c : *list)
        if (c.is_distance()) all += (all.empty() ? "" : " ") + c.content;
    const double last = d.start_angle_deg() + double(d.values.size() - 1) * d.step_deg();
    ++fields[d.content + (all == d.content ? "" : " (of " + all + ")") + ", " +
             std::to_string(d.values.size()) + " beams, " + fmt_deg(d.start_angle_deg()) + " .. " +
             fmt_deg(last) + " deg in " + fmt_deg(d.step_deg()) + " deg steps"];
  }
  std::string out;
  for (const auto& [text, n] : fields)
    out += "\n  " + text + (fields.size() > 1 ? ": " + std::to_string(n) + " scans" : "");
  return out;
}

// `bytes` is the scanner's byte stream (raw capture, or the payloads of a JSON capture).
// `layer`: keep only the telegrams of that layer angle (raw field value).
ScanSet convert_cola(const std::string& path, std::span<const std::uint8_t> bytes, bool binary,
                     std::optional<int> layer) {
  const io::sick::ColaDecodeResult r =
      binary ? io::sick::decode_cola_b(bytes) : io::sick::decode_cola_a(bytes);
  if (r.scans.empty() && r.other_telegrams.empty())
    throw io::InputError(path, 0,
                         std::string("no CoLa-") + (binary ? "B" : "A") + " telegram found (" +
                             std::to_string(r.skipped.size()) + " damaged frames, " +
                             std::to_string(r.garbage_bytes) + " bytes outside frames)");
  warn_skipped(path, r.skipped);
  if (r.scans.empty()) {
    // Say what the file holds instead (an RMS radar capture: LMDradardata), most frequent first.
    std::vector<std::pair<int, std::string>> kinds;
    for (const auto& [name, n] : r.other_telegrams) kinds.emplace_back(-n, name);
    std::sort(kinds.begin(), kinds.end());
    std::cerr << "depal convert: warning: no LMDscandata telegram in " << path << "; it holds";
    constexpr std::size_t kShown = 6;
    for (std::size_t i = 0; i < std::min(kinds.size(), kShown); ++i)
      std::cerr << (i ? ", " : " ") << kinds[i].second << " x " << -kinds[i].first;
    std::cerr << (kinds.size() > kShown ? ", ...\n" : "\n");
  }
  ScanSet c;
  std::vector<io::sick::FrameIssue> unusable;  // parsed, but no scan line to write
  std::map<int, int> layers;                   // layer angle (raw) -> scans
  std::map<std::string, int> status_codes;     // raw distance status code -> beams
  std::vector<const io::sick::LmdScanData*> written;
  const io::sick::LmdScanData* last = nullptr;
  for (std::size_t i = 0; i < r.scans.size(); ++i) {
    const io::sick::LmdScanData& s = r.scans[i];
    const auto* d = s.first_distance();
    if (!d || (d->angular_step == 0 && d->values.size() > 1)) {
      unusable.push_back({r.scan_offsets[i], d ? "angular step 0" : "no distance channel"});
      continue;
    }
    ++layers[s.layer_angle];
    if (layer && s.layer_angle != *layer) continue;
    nlohmann::json h = io::sick::lmd_header_json(s);
    // A retransmitted copy (same counters, same values) is kept but marked.
    h["repeat_of_previous"] = last && last->scan_counter == s.scan_counter &&
                              last->telegram_counter == s.telegram_counter &&
                              last->first_distance()->values == d->values;
    last = &s;
    h["byte_offset"] = r.scan_offsets[i];
    for (std::uint16_t v : d->values)
      if (v < io::sick::kFirstRangeRaw) ++status_codes[std::to_string(v)];
    c.headers.push_back(std::move(h));
    c.scans.push_back(io::sick::to_polar_scan(s));
    written.push_back(&s);
  }
  if (!unusable.empty()) {
    std::cerr << "depal convert: warning: " << unusable.size()
              << " LMDscandata telegram(s) without a usable distance channel skipped\n";
  }
  nlohmann::json layer_counts = nlohmann::json::object();
  std::string layer_list;
  for (const auto& [angle, n] : layers) {
    layer_counts[std::to_string(angle)] = n;
    layer_list += (layer_list.empty() ? "" : ", ") + std::to_string(angle) + ": " +
                  std::to_string(n) + " scans";
  }
  if (layer && written.empty())
    throw io::InputError(path, 0,
                         "no LMDscandata telegram of layer_angle_raw " + std::to_string(*layer) +
                             " (layers in the file: " + (layer_list.empty() ? "none" : layer_list) +
                             ")");
  if (layers.size() > 1 && !layer)
    std::cerr << "depal convert: " << layers.size()
              << " scan layers interleaved (multi-layer scanner, layer_angle_raw " << layer_list
              << "): each scan_NNNN.csv is one layer's scan, its layer_angle_raw is in "
                 "scans.json; --layer RAW keeps one layer\n";
  if (!written.empty())
    std::cerr << "depal convert: SCAN.csv range = the first distance channel:"
              << describe_fields(written) << "\n";
  if (!status_codes.empty()) {
    std::cerr << "depal convert: beams without a range (distance status code: beams):";
    for (const auto& [code, n] : status_codes) std::cerr << " " << code << ": " << n;
    std::cerr << " (0 = no echo or out of range, 1 = dazzled)\n";
  }
  c.summary = {{"other_telegrams", r.other_telegrams}, {"skipped_frames", r.skipped.size()},
               {"skipped", skipped_json(r.skipped)},   {"unusable_scans", skipped_json(unusable)},
               {"garbage_bytes", r.garbage_bytes},     {"layers", layer_counts},
               {"status_codes", status_codes}};
  if (layer) c.summary["layer_kept"] = *layer;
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
                const io::sick::Lms2xxConfig& lms2xx, std::optional<int> layer) {
  const bool cola = format == "cola-b" || format == "cola-a" || format == "pcap-json";
  if (layer && !cola)
    throw std::invalid_argument("--layer applies to cola-b, cola-a and pcap-json only");
  ScanSet c;
  std::string dialect;  // pcap-json: the CoLa dialect found in the payloads
  if (format == "carmen") {
    c = convert_carmen(in);
  } else if (format == "cola-b" || format == "cola-a") {
    const std::string bytes = io::read_file(in);
    c = convert_cola(in, bytes_of(bytes), format == "cola-b", layer);
  } else if (format == "pcap-json") {
    const io::sick::PcapJsonPayloads cap = io::sick::parse_pcap_json(io::read_file(in), in);
    // CoLa-B frames start with 02 02 02 02, CoLa-A ones with a single STX: the first STX tells
    // (a capture may start inside a telegram).
    const auto& b = cap.bytes;
    const auto stx = std::find(b.begin(), b.end(), std::uint8_t{2});
    const bool binary = b.end() - stx >= 4 && stx[1] == 2 && stx[2] == 2 && stx[3] == 2;
    dialect = binary ? "cola-b" : "cola-a";
    c = convert_cola(in, b, binary, layer);
    c.summary["dialect"] = dialect;
    c.summary["packets"] = cap.packets;
  } else if (format == "lms2xx") {
    c = convert_lms2xx(in, lms2xx);
  } else {
    throw std::invalid_argument("unknown --format '" + format + "'");
  }
  write_scan_set(out_dir, format, in, c);
  std::cerr << "depal convert: " << c.scans.size() << " scans (" << format
            << (dialect.empty() ? "" : ", " + dialect + " payloads") << ") from " << in << " -> "
            << out_dir << "\n";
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
      auto layer = std::make_shared<int>(0);
      auto* o_layer = app.add_option("--layer", *layer,
                                     "cola-b, cola-a, pcap-json: keep only the scans of this layer "
                                     "angle (raw telegram value, e.g. MRS1104: 250, 0, -250, -500 "
                                     "in 1/100 deg)")
                          ->check(CLI::Range(-32768, 32767));
      return [=] {
        io::sick::Lms2xxConfig config = *lms;
        if (o_start->count()) {
          config.start_angle_deg = *start;
          config.step_deg = *step;
        }
        return run_convert(*format, *in, *out_dir, config,
                           o_layer->count() ? std::optional<int>(*layer) : std::nullopt);
      };
    });

}  // namespace

}  // namespace depal::cli

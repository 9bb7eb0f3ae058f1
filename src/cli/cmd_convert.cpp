// depal convert: recorded scanner data (CARMEN logs, SICK telegram captures) -> SCAN.csv files
// plus scans.json with every scan's header fields.

#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.hpp"
#include "depal/interfaces/carmen.hpp"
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

std::string scan_file_name(size_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "scan_%04zu.csv", index);
  return buf;
}

int run_convert(const std::string& format, const std::string& in, const std::string& out_dir) {
  Converted c;
  if (format == "carmen") {
    c = convert_carmen(in);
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
          ->check(CLI::IsMember({"carmen"}));
      app.add_option("--in", *in, "Input file")->required();
      app.add_option("--out-dir", *out_dir, "Output folder for scan_NNNN.csv and scans.json")
          ->required();
      return [=] { return run_convert(*format, *in, *out_dir); };
    });

}  // namespace

}  // namespace depal::cli

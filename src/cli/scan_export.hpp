#pragma once
// Writing a set of scans as the convert/scanner-grab output: DIR/scan_NNNN.csv (SCAN.csv) for
// each scan and DIR/scans.json = {"format", "source", "scan_count", "summary", "scans": [header
// fields + "index" + "file"]}. Every file is written atomically.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "depal/geometry/scan.hpp"

namespace depal::cli {

struct ScanSet {
  std::vector<PolarScan> scans;
  std::vector<nlohmann::json> headers;  ///< one per scan
  nlohmann::json summary;               ///< source-specific counts (skipped frames, ...)
};

/// scan_0000.csv, scan_0001.csv, ...
std::string scan_file_name(std::size_t index);

void write_scan_set(const std::string& out_dir, const std::string& format,
                    const std::string& source, const ScanSet& set);

}  // namespace depal::cli

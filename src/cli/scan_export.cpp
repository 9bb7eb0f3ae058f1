#include "scan_export.hpp"

#include <cstdio>

#include "depal/interfaces/scan_csv.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::cli {

std::string scan_file_name(std::size_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "scan_%04zu.csv", index);
  return buf;
}

void write_scan_set(const std::string& out_dir, const std::string& format,
                    const std::string& source, const ScanSet& set) {
  nlohmann::json scans = nlohmann::json::array();
  for (std::size_t i = 0; i < set.scans.size(); ++i) {
    const std::string file = scan_file_name(i);
    io::write_scan_csv(out_dir + "/" + file, set.scans[i]);
    nlohmann::json h = set.headers[i];
    h["index"] = i;
    h["file"] = file;
    scans.push_back(std::move(h));
  }
  const nlohmann::json doc = {{"format", format},
                              {"source", source},
                              {"scan_count", set.scans.size()},
                              {"summary", set.summary},
                              {"scans", std::move(scans)}};
  io::write_file_atomic(out_dir + "/scans.json", doc.dump(2) + "\n");
}

}  // namespace depal::cli

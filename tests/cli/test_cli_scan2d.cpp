#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/shared_data.hpp"

namespace depal::test {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& tag) {
  const fs::path d =
      fs::temp_directory_path() / ("depal_cli_scan2d_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Two simulated scans in d/sim (scan_0000.csv, scan_0001.csv, truth.json).
void simulate(const fs::path& d) {
  ASSERT_EQ(run_shell(cli_path() + " simulate2d --out-dir " + (d / "sim").string() +
                      " --count 2 --seed 5 > /dev/null"),
            0);
}

TEST(CliScan2d, JsonResultWithBoxAndRepeat) {
  const fs::path d = temp_dir("json");
  simulate(d);
  const auto truth = nlohmann::json::parse(slurp(d / "sim" / "truth.json"));
  const auto& box = truth["scans"][0]["box_mm"];
  const std::string box_arg = std::to_string(box[0].get<double>()) + "," +
                              std::to_string(box[1].get<double>()) + "," +
                              std::to_string(box[2].get<double>());
  ASSERT_EQ(run_shell(cli_path() + " scan2d " + (d / "sim" / "scan_0000.csv").string() +
                      " --json --box " + box_arg + " --repeat 5 > " + (d / "r.json").string()),
            0);
  const auto j = nlohmann::json::parse(slurp(d / "r.json"));
  for (const char* k : {"corners", "segments", "rho_mm", "t_split_mm", "timings_us", "grasps"})
    EXPECT_TRUE(j.contains(k)) << k;
  const auto& t = j["timing_us"];
  EXPECT_LE(t["min"].get<double>(), t["median"].get<double>());
  EXPECT_LE(t["median"].get<double>(), t["max"].get<double>());
  EXPECT_EQ(j["grasps"].size(), j["corners"].size());
  fs::remove_all(d);
}

TEST(CliScan2d, OutDirWritesJsonAndSvgPerInputForBothMethods) {
  const fs::path d = temp_dir("out");
  simulate(d);
  for (const char* m : {"paper", "robust"}) {
    const fs::path out = d / m;
    ASSERT_EQ(run_shell(cli_path() + " scan2d " + (d / "sim" / "scan_0000.csv").string() + " " +
                        (d / "sim" / "scan_0001.csv").string() + " --out-dir " + out.string() +
                        " --svg --method " + m),
              0);
    for (const char* stem : {"scan_0000", "scan_0001"}) {
      const auto j = nlohmann::json::parse(slurp(out / (std::string(stem) + ".json")));
      EXPECT_EQ(j["method"], m);
      EXPECT_NE(slurp(out / (std::string(stem) + ".svg")).find("</svg>"), std::string::npos);
    }
  }
  fs::remove_all(d);
}

TEST(CliScan2d, BadInputFilesNameFileAndLineAndWriteNothing) {
  const fs::path d = temp_dir("bad");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"missing_header.csv", "10,1000\n"},
      {"bad_number.csv", "angle_deg,range_mm\n0,1000\n0.25,12x4\n"},
      {"columns.csv", "angle_deg,range_mm\n0,1000,7\n"},
      {"empty.csv", ""},
  };
  const std::vector<std::string> where = {":1:", ":3:", ":2:", "empty"};
  std::ofstream(d / "good.csv") << "angle_deg,range_mm\n0,1000\n0.25,1001\n";
  for (size_t i = 0; i < cases.size(); ++i) {
    const fs::path f = d / cases[i].first;
    std::ofstream(f) << cases[i].second;
    const fs::path out = d / ("out" + std::to_string(i));
    const int rc =
        run_shell(cli_path() + " scan2d " + (d / "good.csv").string() + " " + f.string() +
                  " --out-dir " + out.string() + " 2> " + (d / "err.txt").string());
    EXPECT_EQ(rc, 2) << cases[i].first;
    const std::string err = slurp(d / "err.txt");
    EXPECT_NE(err.find(f.string()), std::string::npos) << err;
    EXPECT_NE(err.find(where[i]), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(out / "good.json")) << "no partial output";
  }
  // Bad options: exit 2 as well.
  EXPECT_EQ(run_shell(cli_path() + " scan2d " + (d / "good.csv").string() +
                      " --json --box 1,2 2> /dev/null"),
            2);
  EXPECT_EQ(run_shell(cli_path() + " scan2d " + (d / "good.csv").string() + " 2> /dev/null"), 2);
  EXPECT_EQ(run_shell(cli_path() + " scan2d " + (d / "good.csv").string() +
                      " --json --method fast 2> /dev/null"),
            2);
  fs::remove_all(d);
}

// Real SICK LMS2xx data: every scan of every CARMEN log through `depal convert` + `depal scan2d`.
TEST(CliScan2d, EveryCarmenScanGivesSaneSegments) {
  DEPAL_REQUIRE_SHARED_DATA(carmen, "carmen");
  const fs::path d = temp_dir("carmen");
  int logs = 0;
  for (const auto& entry : fs::directory_iterator(carmen)) {
    if (entry.path().extension() != ".gz") continue;
    ++logs;
    const fs::path scans = d / entry.path().stem().stem();
    ASSERT_EQ(run_shell(cli_path() + " convert --format carmen --in " + entry.path().string() +
                        " --out-dir " + scans.string() + " > /dev/null"),
              0)
        << entry.path();
    std::vector<fs::path> files;
    for (const auto& f : fs::directory_iterator(scans))
      if (f.path().extension() == ".csv") files.push_back(f.path());
    ASSERT_FALSE(files.empty());
    std::sort(files.begin(), files.end());
    // One scan2d run over all of a log's scans (xargs keeps the command line short).
    const fs::path list = d / "list.txt";
    {
      std::ofstream l(list);
      for (const auto& f : files) l << f.string() << "\n";
    }
    const fs::path out = d / "out";
    fs::remove_all(out);
    ASSERT_EQ(run_shell("xargs -a " + list.string() + " " + cli_path() + " scan2d --out-dir " +
                        out.string()),
              0)
        << entry.path();
    int long_lines = 0, checked = 0;
    long total_valid = 0, total_covered = 0;
    std::vector<double> rms;  // of every segment of the log
    for (const auto& f : files) {
      const auto j = nlohmann::json::parse(slurp(out / (f.stem().string() + ".json")));
      ++checked;
      // Valid beams of the scan and the beams covered by segments.
      std::ifstream in(f);
      std::string line;
      std::getline(in, line);
      int valid = 0;
      while (std::getline(in, line)) {
        const auto comma = line.find(',');
        if (comma != std::string::npos && comma + 1 < line.size() &&
            line.substr(comma + 1) != "nan")
          ++valid;
      }
      int covered = 0;
      double longest = 0.0;
      for (const auto& s : j["segments"]) {
        covered += s["support"].get<int>();
        longest = std::max(longest, s["length_mm"].get<double>());
        rms.push_back(s["rms_mm"].get<double>());
      }
      total_valid += valid;
      total_covered += covered;
      if (longest >= 1000.0) ++long_lines;
    }
    // Most valid beams lie on segments (far, sparse returns and clutter may not), and most
    // lines are tight (median RMS residual within a few centimetres).
    EXPECT_GE(total_covered, 0.6 * total_valid) << entry.path();
    ASSERT_FALSE(rms.empty());
    std::nth_element(rms.begin(), rms.begin() + static_cast<long>(rms.size() / 2), rms.end());
    EXPECT_LE(rms[rms.size() / 2], 30.0) << entry.path();
    std::printf(
        "%s: %d scans, segments cover %.1f %% of %ld valid beams, %d scans with a line >= 1 m\n",
        entry.path().filename().c_str(), checked, 100.0 * total_covered / std::max(1L, total_valid),
        total_valid, long_lines);
    // Indoor logs: walls give long straight lines in most scans.
    EXPECT_GE(long_lines, checked / 2) << entry.path();
  }
  EXPECT_EQ(logs, 6);
  fs::remove_all(d);
}

}  // namespace
}  // namespace depal::test

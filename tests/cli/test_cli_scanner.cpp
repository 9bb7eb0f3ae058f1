#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "depal/interfaces/scan_csv.hpp"
#include "depal/interfaces/text.hpp"
#include "support/shared_data.hpp"

namespace depal::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// depal scanner-sim in the background on a free port (it ends by itself after a few seconds;
// the test stops it earlier by its pid), then depal scanner-grab against it.
TEST(CliScanner, GrabScansFromTheSimulatedScanner) {
  const fs::path dir =
      fs::temp_directory_path() / ("depal_cli_scanner_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path port_file = dir / "port";
  const fs::path pid_file = dir / "pid";
  std::ostringstream start;
  start << "(" << cli_path() << " scanner-sim --port 0 --rate-hz 100 --duration-s 8 --port-file '"
        << port_file.string() << "' 2>'" << (dir / "sim.txt").string() << "' & echo $! > '"
        << pid_file.string() << "')";
  ASSERT_EQ(run_shell(start.str()), 0);
  for (int i = 0; i < 500 && !fs::exists(port_file); ++i) std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(fs::exists(port_file)) << "scanner-sim did not start";
  const std::string port(io::trim(io::read_file(port_file.string())));
  const fs::path out = dir / "out";
  const int rc = run_shell(cli_path() + " scanner-grab --port " + port + " --count 5 --out-dir '" +
                           out.string() + "' 2>'" + (dir / "grab.txt").string() + "'");
  run_shell("kill -TERM " + std::string(io::trim(io::read_file(pid_file.string()))) +
            " 2>/dev/null");
  ASSERT_EQ(rc, 0) << io::read_file((dir / "grab.txt").string());
  const auto doc = nlohmann::json::parse(io::read_file((out / "scans.json").string()));
  ASSERT_EQ(doc.at("scan_count"), 5);
  EXPECT_EQ(doc.at("summary").at("connects"), 1);
  for (int k = 1; k < 5; ++k)
    EXPECT_EQ(doc.at("scans")[k].at("scan_counter").get<int>(),
              doc.at("scans")[k - 1].at("scan_counter").get<int>() + 1);
  const PolarScan s = io::read_scan_csv((out / "scan_0004.csv").string());
  ASSERT_EQ(s.beams.size(), 401u);
  EXPECT_NEAR(rad2deg(s.beams.front().angle_rad), -50.0, 1e-9);
  // Nothing listens any more: a clear failure, exit 1.
  for (int i = 0;
       i < 250 && run_shell("kill -0 " + std::string(io::trim(io::read_file(pid_file.string()))) +
                            " 2>/dev/null") == 0;
       ++i)
    std::this_thread::sleep_for(20ms);
  EXPECT_EQ(run_shell(cli_path() + " scanner-grab --port " + port +
                      " --count 1 --timeout-ms 200 --attempts 1 --out-dir '" +
                      (dir / "none").string() + "' 2>'" + (dir / "grab2.txt").string() + "'"),
            1);
  EXPECT_NE(io::read_file((dir / "grab2.txt").string()).find("cannot connect"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace depal::test

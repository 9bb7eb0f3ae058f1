#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "depal/interfaces/carmen.hpp"
#include "depal/interfaces/error.hpp"
#include "depal/interfaces/text.hpp"
#include "support/shared_data.hpp"

namespace depal::io {
namespace {

// A FLASER line with n beams: ranges(i) in metres, then the 9 tail fields.
std::string flaser(int n, double (*range)(int),
                   const std::string& tail = "1.5 -2 0.25 1.4 -2.1 0.2 1000.5 robot 1000.75") {
  std::ostringstream s;
  s << "FLASER " << n;
  for (int i = 0; i < n; ++i) s << " " << range(i);
  s << " " << tail << "\n";
  return s.str();
}

double ramp(int i) {
  return 1.0 + 0.001 * i;
}

std::string error_of(const std::string& text) {
  try {
    parse_carmen_log(text, "x.log");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Carmen, ParsesBeamsAnglesAndHeader) {
  const std::string text = "# comment\nPARAM a b nohost 0\nODOM 1 2 3 4 5 6 7 h 8\n" +
                           flaser(181, ramp) + "ODOM 1 2 3 4 5 6 7 h 8\n";
  const CarmenLog log = parse_carmen_log(text, "x.log");
  ASSERT_EQ(log.scans.size(), 1u);
  EXPECT_EQ(log.line_count, 5);
  EXPECT_EQ(log.skipped_messages.at("ODOM"), 2);
  EXPECT_EQ(log.skipped_messages.at("PARAM"), 1);
  EXPECT_EQ(log.skipped_messages.at("#"), 1);
  const CarmenScan& s = log.scans[0];
  EXPECT_EQ(s.line, 4);
  ASSERT_EQ(s.scan.beams.size(), 181u);
  EXPECT_NEAR(rad2deg(s.scan.beams.front().angle_rad), -90.0, 1e-12);
  EXPECT_NEAR(rad2deg(s.scan.beams[90].angle_rad), 0.0, 1e-12);
  EXPECT_NEAR(rad2deg(s.scan.beams.back().angle_rad), 90.0, 1e-12);
  for (int i = 0; i < 181; ++i) EXPECT_DOUBLE_EQ(s.scan.beams[i].range_mm, 1000.0 + i);
  EXPECT_EQ(s.no_return_count, 0);
  EXPECT_DOUBLE_EQ(s.laser_pose.x_m, 1.5);
  EXPECT_DOUBLE_EQ(s.laser_pose.y_m, -2.0);
  EXPECT_DOUBLE_EQ(s.laser_pose.theta_rad, 0.25);
  EXPECT_DOUBLE_EQ(s.odom_pose.x_m, 1.4);
  EXPECT_DOUBLE_EQ(s.odom_pose.theta_rad, 0.2);
  EXPECT_DOUBLE_EQ(s.timestamp_s, 1000.5);
  EXPECT_EQ(s.host, "robot");
  EXPECT_DOUBLE_EQ(s.logger_timestamp_s, 1000.75);
  const nlohmann::json h = carmen_header_json(s);
  EXPECT_EQ(h.at("beams"), 181);
  EXPECT_EQ(h.at("host"), "robot");
  EXPECT_DOUBLE_EQ(h.at("laser_pose").at("theta_rad").get<double>(), 0.25);
}

TEST(Carmen, BeamCountsGiveTheCarmenSteps) {
  for (const auto& [n, step, last] :
       {std::tuple{180, 1.0, 89.0}, {181, 1.0, 90.0}, {360, 0.5, 89.5}, {361, 0.5, 90.0}}) {
    const CarmenLog log = parse_carmen_log(flaser(n, ramp), "x.log");
    ASSERT_EQ(log.scans.size(), 1u);
    const CarmenScan& s = log.scans[0];
    EXPECT_EQ(s.step_deg, step) << n;
    ASSERT_EQ(s.scan.beams.size(), static_cast<size_t>(n));
    EXPECT_NEAR(rad2deg(s.scan.beams.back().angle_rad), last, 1e-9) << n;
  }
}

TEST(Carmen, SentinelsAndOutOfRangeAreNoReturn) {
  const auto r = [](int i) {
    constexpr double v[] = {81.91, 81.83, 50.0, 32.767, 0.0, -1.0, 80.5, 2.5};
    return i < 8 ? v[i] : 3.0;
  };
  const CarmenScan s = parse_carmen_log(flaser(180, r), "x.log").scans.at(0);
  for (int i = 0; i < 7; ++i) EXPECT_FALSE(s.scan.beams[i].valid()) << i;
  EXPECT_DOUBLE_EQ(s.scan.beams[7].range_mm, 2500.0);
  EXPECT_DOUBLE_EQ(s.scan.beams[8].range_mm, 3000.0);
  EXPECT_EQ(s.no_return_count, 7);
  // A configurable sentinel list: without 50 m, 50 m is a return.
  CarmenConfig c;
  c.no_return_m = {81.91};
  const CarmenScan t = parse_carmen_log(flaser(180, r), "x.log", c).scans.at(0);
  EXPECT_DOUBLE_EQ(t.scan.beams[2].range_mm, 50000.0);
}

TEST(Carmen, BadInputNamesTheLine) {
  EXPECT_NE(error_of("ODOM 1\nFLASER\n").find("x.log:2: FLASER: missing beam count"),
            std::string::npos);
  EXPECT_NE(error_of("FLASER abc 1 2\n").find("x.log:1: FLASER: bad beam count 'abc'"),
            std::string::npos);
  EXPECT_NE(error_of(flaser(401, ramp)).find("x.log:1: FLASER: unsupported beam count 401"),
            std::string::npos);
  EXPECT_NE(error_of("FLASER 180 1 2 3\n").find("x.log:1: FLASER: expected 191 fields"),
            std::string::npos);
  std::string bad = flaser(180, ramp);
  bad.replace(bad.find(" 1.001 "), 7, " 1.0x1 ");
  EXPECT_NE(error_of(bad).find("x.log:1: FLASER: bad range '1.0x1'"), std::string::npos);
  EXPECT_NE(error_of(flaser(180, ramp, "1 2 3 4 5 6 t h 8")).find("bad timestamp 't'"),
            std::string::npos);
  EXPECT_NE(error_of(flaser(180, ramp, "1 2 nan 4 5 6 7 h 8")).find("bad laser pose 'nan'"),
            std::string::npos);
}

TEST(Carmen, ReadsGzipAndPlainFilesAndRejectsCorruptOnes) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("depal_carmen_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string text = flaser(361, ramp) + flaser(361, ramp);
  write_file_atomic((dir / "plain.log").string(), text);
  EXPECT_EQ(read_carmen_log((dir / "plain.log").string()).scans.size(), 2u);

  const std::string gz = (dir / "log.gz").string();
  {
    gzFile f = gzopen(gz.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(gzwrite(f, text.data(), static_cast<unsigned>(text.size())),
              static_cast<int>(text.size()));
    gzclose(f);
  }
  EXPECT_EQ(read_carmen_log(gz).scans.size(), 2u);

  const std::string whole = read_file(gz);
  write_file_atomic((dir / "cut.gz").string(), whole.substr(0, whole.size() / 2));
  EXPECT_THROW(read_carmen_log((dir / "cut.gz").string()), InputError);
  EXPECT_THROW(read_carmen_log((dir / "missing.gz").string()), InputError);
  fs::remove_all(dir);
}

// Every FLASER line of every real log: the supported counts, plausible ranges, spot values of the
// first scan (line number, first and last beam, read off the log with zcat).
TEST(Carmen, RealLogsDecode) {
  DEPAL_REQUIRE_SHARED_DATA(dir, "carmen");
  struct Expect {
    const char* file;
    size_t scans, beams;
    int first_line;
    double first_mm, last_mm;  // NaN = no return
  };
  const double none = std::nan("");
  const Expect expected[] = {{"aces-corrected.log.gz", 440, 180, 144, 6660, 1640},
                             {"belgioioso-corrected.log.gz", 395, 361, 276, 4660, 2560},
                             {"csail-corrected.log.gz", 406, 361, 184, none, 2120},
                             {"freiburg-079-corrected.log.gz", 4791, 360, 192, 1650, 1000},
                             {"intel-corrected.log.gz", 910, 180, 175, 1090, 1230},
                             {"orebro-corrected.log.gz", 237, 181, 2, 3460, 2134}};
  for (const Expect& e : expected) {
    const CarmenLog log = read_carmen_log((dir / e.file).string());
    ASSERT_EQ(log.scans.size(), e.scans) << e.file;
    const CarmenScan& first = log.scans.front();
    EXPECT_EQ(first.line, e.first_line) << e.file;
    const auto same = [](double got, double want) {
      return std::isnan(want) ? std::isnan(got) : got == want;
    };
    EXPECT_TRUE(same(first.scan.beams.front().range_mm, e.first_mm)) << e.file;
    EXPECT_TRUE(same(first.scan.beams.back().range_mm, e.last_mm)) << e.file;
    size_t valid = 0, total = 0;
    for (const CarmenScan& s : log.scans) {
      ASSERT_EQ(s.scan.beams.size(), e.beams) << e.file;
      for (const Beam& b : s.scan.beams) {
        ++total;
        if (!b.valid()) continue;
        ++valid;
        EXPECT_LT(b.range_mm, 80000.0);
      }
    }
    EXPECT_GT(static_cast<double>(valid), 0.5 * static_cast<double>(total)) << e.file;
  }
}

}  // namespace
}  // namespace depal::io

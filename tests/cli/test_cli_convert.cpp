#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "depal/interfaces/cola.hpp"
#include "depal/interfaces/lms2xx.hpp"
#include "depal/interfaces/scan_csv.hpp"
#include "depal/interfaces/text.hpp"
#include "support/shared_data.hpp"

namespace depal::test {
namespace {

namespace fs = std::filesystem;

class CliConvert : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("depal_cli_convert_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  int convert(const std::string& format, const std::string& in, const fs::path& out) const {
    return run_shell(cli_path() + " convert --format " + format + " --in '" + in + "' --out-dir '" +
                     out.string() + "' 2>'" + (dir_ / "stderr.txt").string() + "'");
  }
  std::string stderr_text() const { return io::read_file((dir_ / "stderr.txt").string()); }
  fs::path dir_;
};

TEST_F(CliConvert, CarmenLogToScanFiles) {
  DEPAL_REQUIRE_SHARED_DATA(carmen, "carmen");
  const fs::path out = dir_ / "out";
  ASSERT_EQ(convert("carmen", (carmen / "orebro-corrected.log.gz").string(), out), 0)
      << stderr_text();
  const auto doc = nlohmann::json::parse(io::read_file((out / "scans.json").string()));
  EXPECT_EQ(doc.at("format"), "carmen");
  ASSERT_EQ(doc.at("scan_count"), 237);
  ASSERT_EQ(doc.at("scans").size(), 237u);
  EXPECT_EQ(doc.at("scans")[0].at("file"), "scan_0000.csv");
  EXPECT_EQ(doc.at("scans")[0].at("line"), 2);
  EXPECT_TRUE(fs::exists(out / "scan_0236.csv"));
  EXPECT_FALSE(fs::exists(out / "scan_0237.csv"));
  const PolarScan s = io::read_scan_csv((out / "scan_0000.csv").string());
  ASSERT_EQ(s.beams.size(), 181u);
  EXPECT_NEAR(rad2deg(s.beams[0].angle_rad), -90.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.beams[0].range_mm, 3460.0);
}

TEST_F(CliConvert, ColaBCaptureToScanFiles) {
  DEPAL_REQUIRE_SHARED_DATA(cola, "sick_cola");
  const fs::path out = dir_ / "out";
  ASSERT_EQ(convert("cola-b", (cola / "lms111_from_scanner.cola").string(), out), 0)
      << stderr_text();
  const auto doc = nlohmann::json::parse(io::read_file((out / "scans.json").string()));
  ASSERT_EQ(doc.at("scan_count"), 175);
  EXPECT_EQ(doc.at("summary").at("skipped_frames"), 0);
  int repeats = 0;
  for (const auto& h : doc.at("scans")) repeats += h.at("repeat_of_previous").get<bool>();
  EXPECT_EQ(repeats, 3);
  const auto& h = doc.at("scans")[0];
  EXPECT_EQ(h.at("serial_number"), 0x0114097A);
  EXPECT_EQ(h.at("scan_frequency_hz"), 50.0);
  EXPECT_EQ(h.at("channels")[0].at("content"), "DIST1");
  const PolarScan s = io::read_scan_csv((out / "scan_0174.csv").string());
  ASSERT_EQ(s.beams.size(), 541u);
  EXPECT_NEAR(rad2deg(s.beams.front().angle_rad), -45.0, 1e-9);
  EXPECT_NEAR(rad2deg(s.beams.back().angle_rad), 225.0, 1e-9);
}

TEST_F(CliConvert, PcapJsonCaptureGivesTheSameScans) {
  DEPAL_REQUIRE_SHARED_DATA(cola, "sick_cola");
  ASSERT_EQ(convert("pcap-json", (cola / "20210302_lms111.pcapng.json").string(), dir_ / "json"), 0)
      << stderr_text();
  ASSERT_EQ(convert("cola-b", (cola / "lms111_from_scanner.cola").string(), dir_ / "raw"), 0);
  const auto doc = nlohmann::json::parse(io::read_file((dir_ / "json" / "scans.json").string()));
  EXPECT_EQ(doc.at("scan_count"), 175);
  EXPECT_EQ(doc.at("summary").at("dialect"), "cola-b");
  for (const char* f : {"scan_0000.csv", "scan_0100.csv", "scan_0174.csv"})
    EXPECT_EQ(io::read_file((dir_ / "json" / f).string()),
              io::read_file((dir_ / "raw" / f).string()))
        << f;
}

TEST_F(CliConvert, DamagedFramesAreWarnedAndSkipped) {
  DEPAL_REQUIRE_SHARED_DATA(cola, "sick_cola");
  std::string bytes = io::read_file((cola / "lms111_from_scanner.cola").string());
  bytes[bytes.size() - 1] ^= 0x01;  // checksum of the last frame
  const fs::path in = dir_ / "damaged.cola";
  io::write_file_atomic(in.string(), bytes);
  ASSERT_EQ(convert("cola-b", in.string(), dir_ / "out"), 0) << stderr_text();
  EXPECT_NE(stderr_text().find("warning: 1 frame(s)"), std::string::npos) << stderr_text();
  EXPECT_NE(stderr_text().find("checksum mismatch"), std::string::npos) << stderr_text();
  const auto doc = nlohmann::json::parse(io::read_file((dir_ / "out" / "scans.json").string()));
  EXPECT_EQ(doc.at("scan_count"), 174);
  EXPECT_EQ(doc.at("summary").at("skipped_frames"), 1);
}

TEST_F(CliConvert, Lms2xxSerialCaptureToScanFiles) {
  io::sick::Lms2xxScan scan;
  for (int i = 0; i < 401; ++i) scan.values.push_back(static_cast<std::uint16_t>(1000 + i));
  std::string bytes = "\x06";  // an ACK byte before the reply, as on the serial line
  for (int k = 0; k < 2; ++k) {
    const auto f = io::sick::lms2xx_frame(0x80, io::sick::encode_lms2xx_b0(scan));
    bytes.append(f.begin(), f.end());
  }
  const fs::path in = dir_ / "lms200.bin";
  io::write_file_atomic(in.string(), bytes);
  const fs::path out = dir_ / "out";
  ASSERT_EQ(convert("lms2xx", in.string(), out), 0) << stderr_text();
  const auto doc = nlohmann::json::parse(io::read_file((out / "scans.json").string()));
  EXPECT_EQ(doc.at("scan_count"), 2);
  EXPECT_EQ(doc.at("scans")[1].at("unit_mm"), 1.0);
  const PolarScan s = io::read_scan_csv((out / "scan_0001.csv").string());
  ASSERT_EQ(s.beams.size(), 401u);
  EXPECT_NEAR(rad2deg(s.beams.front().angle_rad), -50.0, 1e-9);
  EXPECT_NEAR(rad2deg(s.beams.back().angle_rad), 50.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.beams[400].range_mm, 1400.0);
  // Explicit angles.
  EXPECT_EQ(
      run_shell(cli_path() + " convert --format lms2xx --in '" + in.string() + "' --out-dir '" +
                (dir_ / "out2").string() + "' --start-deg 40 --step-deg 0.25 2>/dev/null"),
      0);
  const PolarScan t = io::read_scan_csv((dir_ / "out2" / "scan_0000.csv").string());
  EXPECT_NEAR(rad2deg(t.beams.back().angle_rad), 140.0, 1e-9);
  EXPECT_EQ(
      run_shell(cli_path() + " convert --format lms2xx --in '" + in.string() + "' --out-dir '" +
                (dir_ / "out3").string() + "' --start-deg 40 --step-deg 0 2>/dev/null"),
      2);
}

TEST_F(CliConvert, TelegramsWithoutAUsableDistanceChannelAreSkipped) {
  io::sick::LmdScanData s;
  io::sick::LmdChannel rssi;
  rssi.content = "RSSI1";
  rssi.angular_step = 5000;
  rssi.values = {1, 2, 3};
  s.channels16.push_back(rssi);
  std::string bytes;
  const auto append = [&](const io::sick::LmdScanData& t) {
    const auto f = io::sick::frame_cola_b(io::sick::encode_lmd_payload_b(t));
    bytes.append(f.begin(), f.end());
  };
  append(s);  // no DIST channel
  s.channels16[0].content = "DIST1";
  s.channels16[0].angular_step = 0;
  append(s);  // every beam at the same angle
  s.channels16[0].angular_step = 5000;
  append(s);  // fine
  const fs::path in = dir_ / "mixed.cola";
  io::write_file_atomic(in.string(), bytes);
  ASSERT_EQ(convert("cola-b", in.string(), dir_ / "out"), 0) << stderr_text();
  EXPECT_NE(stderr_text().find("2 LMDscandata telegram(s) without a usable distance channel"),
            std::string::npos)
      << stderr_text();
  const auto doc = nlohmann::json::parse(io::read_file((dir_ / "out" / "scans.json").string()));
  EXPECT_EQ(doc.at("scan_count"), 1);
  EXPECT_EQ(doc.at("summary").at("unusable_scans").size(), 2u);
  EXPECT_EQ(io::read_scan_csv((dir_ / "out" / "scan_0000.csv").string()).beams.size(), 3u);
}

TEST_F(CliConvert, BadInputExitsTwoAndNamesTheFile) {
  const fs::path bad = dir_ / "bad.log";
  io::write_file_atomic(bad.string(), "FLASER 180 1 2 3\n");
  EXPECT_EQ(convert("carmen", bad.string(), dir_ / "out"), 2);
  EXPECT_NE(stderr_text().find("bad.log:1: FLASER"), std::string::npos) << stderr_text();
  EXPECT_FALSE(fs::exists(dir_ / "out" / "scans.json"));
  EXPECT_EQ(convert("carmen", (dir_ / "missing.log").string(), dir_ / "out"), 2);
  EXPECT_NE(stderr_text().find("missing.log: cannot open"), std::string::npos) << stderr_text();
  EXPECT_EQ(convert("nosuch", bad.string(), dir_ / "out"), 2);
  EXPECT_EQ(convert("cola-b", bad.string(), dir_ / "out"), 2);
  EXPECT_NE(stderr_text().find("bad.log: no CoLa-B telegram found"), std::string::npos)
      << stderr_text();
  EXPECT_EQ(convert("cola-a", bad.string(), dir_ / "out"), 2);
  EXPECT_EQ(convert("lms2xx", bad.string(), dir_ / "out"), 2);
  EXPECT_NE(stderr_text().find("no LMS2xx telegram"), std::string::npos) << stderr_text();
  EXPECT_FALSE(fs::exists(dir_ / "out" / "scans.json"));
}

}  // namespace
}  // namespace depal::test

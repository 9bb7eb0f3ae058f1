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

// An MRS1104 streams its four layers as separate telegrams (layer angle 250, 0, -250, -500 in
// 1/100 deg, as in sick_scan_xd's MRS1104 capture): convert says so, and --layer keeps one.
TEST_F(CliConvert, MultiLayerTelegramsAreReportedAndOneLayerCanBeKept) {
  io::sick::LmdScanData s;
  io::sick::LmdChannel d;
  d.content = "DIST1";
  d.start_angle = -475000;
  d.angular_step = 2500;
  s.channels16.push_back(d);
  std::string bytes;
  for (int cycle = 0; cycle < 2; ++cycle) {
    for (const std::int16_t layer : {250, 0, -250, -500}) {
      s.layer_angle = layer;
      // raw 2: a status code of the distance channel (no return), not 2 mm
      s.channels16[0].values = {static_cast<std::uint16_t>(1000 + layer), 2, 3000};
      ++s.scan_counter;
      const auto f = io::sick::frame_cola_b(io::sick::encode_lmd_payload_b(s));
      bytes.append(f.begin(), f.end());
    }
  }
  const fs::path in = dir_ / "mrs1104.cola";
  io::write_file_atomic(in.string(), bytes);
  ASSERT_EQ(convert("cola-b", in.string(), dir_ / "all"), 0) << stderr_text();
  const std::string all_err = stderr_text();
  EXPECT_NE(all_err.find("4 scan layers interleaved"), std::string::npos) << all_err;
  EXPECT_NE(all_err.find("-500: 2 scans"), std::string::npos) << all_err;
  EXPECT_NE(all_err.find("DIST1, 3 beams, -47.5 .. -47 deg in 0.25 deg steps"), std::string::npos)
      << all_err;
  EXPECT_NE(all_err.find("2: 8"), std::string::npos) << all_err;  // status code 2 on 8 beams
  auto doc = nlohmann::json::parse(io::read_file((dir_ / "all" / "scans.json").string()));
  EXPECT_EQ(doc.at("scan_count"), 8);
  EXPECT_EQ(doc.at("summary").at("layers"),
            (nlohmann::json{{"-250", 2}, {"-500", 2}, {"0", 2}, {"250", 2}}));
  EXPECT_EQ(doc.at("scans")[1].at("layer_angle_raw"), 0);
  EXPECT_FALSE(io::read_scan_csv((dir_ / "all" / "scan_0000.csv").string()).beams[1].valid());

  const auto keep = [&](int layer, const fs::path& out) {
    return run_shell(cli_path() + " convert --format cola-b --in '" + in.string() +
                     "' --out-dir '" + out.string() + "' --layer " + std::to_string(layer) +
                     " 2>'" + (dir_ / "stderr.txt").string() + "'");
  };
  ASSERT_EQ(keep(0, dir_ / "flat"), 0) << stderr_text();
  EXPECT_EQ(stderr_text().find("interleaved"), std::string::npos) << stderr_text();
  doc = nlohmann::json::parse(io::read_file((dir_ / "flat" / "scans.json").string()));
  EXPECT_EQ(doc.at("scan_count"), 2);
  EXPECT_EQ(doc.at("summary").at("layer_kept"), 0);
  for (const auto& h : doc.at("scans")) EXPECT_EQ(h.at("layer_angle_raw"), 0);
  EXPECT_DOUBLE_EQ(io::read_scan_csv((dir_ / "flat" / "scan_0001.csv").string()).beams[0].range_mm,
                   1000.0);
  EXPECT_EQ(keep(7, dir_ / "none"), 2);
  EXPECT_NE(stderr_text().find("no LMDscandata telegram of layer_angle_raw 7 (layers in the file: "
                               "-500: 2 scans, -250: 2 scans, 0: 2 scans, 250: 2 scans)"),
            std::string::npos)
      << stderr_text();
  EXPECT_FALSE(fs::exists(dir_ / "none" / "scans.json"));
}

// An RMS radar capture (sick_scan_xd's 20221018_rms_1xxx_ascii: CoLa-A start-up dialogue, then
// LMDradardata) has no scan: convert writes none and says what the file holds.
TEST_F(CliConvert, CaptureWithoutScansSaysWhatItHolds) {
  std::string bytes;
  for (const char* t :
       {"sRN DItype", "sRA DItype F RMS1731C-636111", "sEN LMDradardata 1", "sEA LMDradardata 1",
        "sSN LMDradardata 1 1 1 0 0", "sSN LMDradardata 1 1 2 0 0"})
    bytes += io::sick::frame_cola_a(t);
  const fs::path in = dir_ / "rms.cola";
  io::write_file_atomic(in.string(), bytes);
  ASSERT_EQ(convert("cola-a", in.string(), dir_ / "out"), 0) << stderr_text();
  EXPECT_NE(stderr_text().find("no LMDscandata telegram in " + in.string() +
                               "; it holds sSN LMDradardata x 2, sEA LMDradardata x 1"),
            std::string::npos)
      << stderr_text();
  const auto doc = nlohmann::json::parse(io::read_file((dir_ / "out" / "scans.json").string()));
  EXPECT_EQ(doc.at("scan_count"), 0);
  EXPECT_EQ(doc.at("summary").at("other_telegrams").at("sSN LMDradardata"), 2);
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

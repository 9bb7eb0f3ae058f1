#include <gtest/gtest.h>

#include <sstream>

#include "depal/interfaces/scan_csv.hpp"
#include "support/input_error.hpp"

namespace depal::io {
namespace {

PolarScan parse(const std::string& text) {
  std::istringstream in(text);
  return parse_scan_csv(in, "SCAN.csv");
}

std::string error_of(const std::string& text) {
  return test::input_error_of([&] { parse(text); });
}

TEST(ScanCsv, ParsesReturnsAndNoReturns) {
  const auto s = parse("angle_deg,range_mm\n-1,1000\n0,\n1,nan\n2,0\n3,-5\n4,1234.5\n");
  ASSERT_EQ(s.beams.size(), 6u);
  EXPECT_TRUE(s.beams[0].valid());
  EXPECT_FALSE(s.beams[1].valid());
  EXPECT_FALSE(s.beams[2].valid());
  EXPECT_FALSE(s.beams[3].valid());
  EXPECT_FALSE(s.beams[4].valid());
  EXPECT_DOUBLE_EQ(s.beams[5].range_mm, 1234.5);
  EXPECT_NEAR(s.beams[0].angle_rad, deg2rad(-1), 1e-15);
}

TEST(ScanCsv, RoundTrip) {
  PolarScan s;
  for (int i = 0; i < 50; ++i) {
    Beam b;
    b.angle_rad = deg2rad(-50 + 0.25 * i);
    if (i % 7) b.range_mm = 900.0 + 10 * i;
    s.beams.push_back(b);
  }
  std::ostringstream out;
  write_scan_csv(out, s);
  const auto back = parse(out.str());
  ASSERT_EQ(back.beams.size(), s.beams.size());
  for (size_t i = 0; i < s.beams.size(); ++i) {
    EXPECT_NEAR(back.beams[i].angle_rad, s.beams[i].angle_rad, 1e-9);
    EXPECT_EQ(back.beams[i].valid(), s.beams[i].valid());
    if (s.beams[i].valid()) {
      EXPECT_DOUBLE_EQ(back.beams[i].range_mm, s.beams[i].range_mm);
    }
  }
}

// Found by fuzz_scan_csv: beams closer than 6 significant digits were written with equal angles,
// and a huge angle became an infinite one, so the written file could not be read back.
TEST(ScanCsv, WrittenScansAreAlwaysReadable) {
  const auto back = [](const std::string& text) {
    std::ostringstream out;
    write_scan_csv(out, parse(text));
    return parse(out.str());
  };
  const auto close = back("angle_deg,range_mm\n1.0000001,5\n1.0000002,6\n1.00000021,\n");
  ASSERT_EQ(close.beams.size(), 3u);
  EXPECT_LT(close.beams[0].angle_rad, close.beams[1].angle_rad);
  EXPECT_NEAR(close.beams[1].angle_rad, deg2rad(1.0000002), 1e-15);
  // Adjacent doubles in radians that rad2deg maps to one value stay strictly increasing.
  PolarScan tight;
  double a = 0.3;
  for (int i = 0; i < 100; ++i, a = std::nextafter(a, 1.0)) tight.beams.push_back({a, 1000.0});
  std::ostringstream out;
  write_scan_csv(out, tight);
  EXPECT_EQ(parse(out.str()).beams.size(), 100u);
  EXPECT_NE(error_of("angle_deg,range_mm\n1e308,2\n").find("SCAN.csv:2: bad angle_deg"),
            std::string::npos);
}

TEST(ScanCsv, BadInputNamesFileAndLine) {
  EXPECT_EQ(error_of(""), "SCAN.csv: empty file (expected header 'angle_deg,range_mm')");
  EXPECT_NE(error_of("angle,range\n1,2\n").find("SCAN.csv:1: expected header"), std::string::npos);
  EXPECT_NE(error_of("angle_deg,range_mm\n1,2\nx,3\n").find("SCAN.csv:3: bad angle_deg 'x'"),
            std::string::npos);
  EXPECT_NE(error_of("angle_deg,range_mm\n1,2,3\n").find("SCAN.csv:2: expected 2 fields"),
            std::string::npos);
  EXPECT_NE(error_of("angle_deg,range_mm\n1,12abc\n").find("SCAN.csv:2: bad range_mm"),
            std::string::npos);
  EXPECT_NE(error_of("angle_deg,range_mm\n1,2\n1,3\n").find("SCAN.csv:3: angles must increase"),
            std::string::npos);
}

}  // namespace
}  // namespace depal::io

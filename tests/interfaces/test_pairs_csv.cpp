#include <gtest/gtest.h>

#include <sstream>

#include "depal/interfaces/pairs_csv.hpp"
#include "support/input_error.hpp"

namespace depal::io {
namespace {

PointPairs parse(const std::string& text) {
  std::istringstream in(text);
  return parse_pairs_csv(in, "PAIRS.csv");
}

std::string error_of(const std::string& text) {
  return test::input_error_of([&] { parse(text); });
}

const std::string kHeader = "sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm\n";

TEST(PairsCsv, ParsesPairsAndSkipsBlankLines) {
  const auto p = parse(kHeader + "1,2,3,4,5,6\n\n-1.5, 2e3 ,0,7,8,9\r\n");
  ASSERT_EQ(p.p_sensor.size(), 2u);
  EXPECT_EQ(p.p_sensor[1], Vec3(-1.5, 2000, 0));
  EXPECT_EQ(p.p_tool[0], Vec3(4, 5, 6));
  EXPECT_EQ(p.line, (std::vector<int>{2, 4}));
}

TEST(PairsCsv, RoundTrip) {
  PointPairs p;
  for (int i = 0; i < 5; ++i) {
    p.p_sensor.emplace_back(100.25 * i, -3.5 * i, 1000.0 / (i + 1));
    p.p_tool.emplace_back(-7.125 * i, 12.0, i * i * 0.5);
  }
  std::ostringstream out;
  write_pairs_csv(out, p);
  const auto back = parse(out.str());
  ASSERT_EQ(back.p_sensor.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_LT((back.p_sensor[i] - p.p_sensor[i]).norm(), 1e-6);
    EXPECT_LT((back.p_tool[i] - p.p_tool[i]).norm(), 1e-6);
  }
}

TEST(PairsCsv, BadInputNamesFileAndLine) {
  EXPECT_EQ(error_of(""),
            "PAIRS.csv: empty file (expected header 'sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm')");
  EXPECT_EQ(error_of("x,y,z\n"),
            "PAIRS.csv:1: expected header 'sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm', got 'x,y,z'");
  EXPECT_EQ(error_of(kHeader + "1,2,3,4,5\n"),
            "PAIRS.csv:2: expected 6 fields (sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm), got 5");
  EXPECT_EQ(error_of(kHeader + "1,2,3,4,5,6\n1,2,abc,4,5,6\n"), "PAIRS.csv:3: bad sz_mm 'abc'");
  EXPECT_EQ(error_of(kHeader + "1,2,3,nan,5,6\n"), "PAIRS.csv:2: bad tx_mm 'nan'");
  EXPECT_EQ(error_of(kHeader + "1,2,3,4,5,\n"), "PAIRS.csv:2: bad tz_mm ''");
}

}  // namespace
}  // namespace depal::io

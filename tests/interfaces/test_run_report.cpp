#include <gtest/gtest.h>

#include "depal/interfaces/run_report.hpp"
#include "depal/sim/run_pallet.hpp"

namespace depal::io {
namespace {

TEST(RunReport, JsonHasTheIssueFieldsAndHtmlHasAViewPerPick) {
  const sim::Scene s = sim::random_pallet(sim::PalletMode::layer2d, 2);
  const auto c =
      sim::fit_cell_to_scene(cell::CellConfig::paper_setup(), s, sim::PalletMode::layer2d);
  sim::SimRun run;
  const auto r = sim::run_pallet(sim::PalletMode::layer2d, c, s, sim::CellTruth::from(c),
                                 sim::Perception::oracle(), 1, &run);
  const auto j = run_result_json(r);
  for (const char* k :
       {"picks", "picked", "failed", "interventions", "time_s", "picks_per_hour", "left"})
    EXPECT_TRUE(j.contains(k)) << k;
  ASSERT_EQ(j["picks"].size(), r.picks.size());
  for (const char* k : {"box", "grasp", "ok", "cycle_s"})
    EXPECT_TRUE(j["picks"][0].contains(k)) << k;
  EXPECT_TRUE(j["picks"][0]["grasp"].contains("position_mm"));
  ReportInput in{"test <run>", &run.cell->scene, &r, run.log, c.T_base_pallet};
  const std::string html = format_run_report_html(in);
  size_t views = 0;
  for (size_t p = html.find("<div class='pick'>"); p != std::string::npos;
       p = html.find("<div class='pick'>", p + 1))
    ++views;
  EXPECT_EQ(views, r.picks.size() + 1);  // before every pick, and after the last
  EXPECT_NE(html.find("test &lt;run&gt;"), std::string::npos);  // escaped
  EXPECT_EQ(html.find("<script"), std::string::npos);           // self-contained, static
}

}  // namespace
}  // namespace depal::io

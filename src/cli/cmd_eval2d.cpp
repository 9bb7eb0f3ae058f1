// depal eval2d: the paper's Table 1 protocol on simulated layer scans, both methods side by side.

#include <cstdio>
#include <iostream>

#include "command.hpp"
#include "depal/algorithms/layer_scan.hpp"
#include "depal/interfaces/scan2d_json.hpp"
#include "depal/sim/layer_eval.hpp"

namespace depal::cli {

namespace {

struct Options {
  std::uint64_t seed = 1;
  int count = 500;
  bool json = false;
};

void print_table(const sim::CornerEvalResult& paper, const sim::CornerEvalResult& robust) {
  const auto row = [&](const char* name, const sim::ErrorStat& p, const sim::ErrorStat& r) {
    std::printf("%-34s %8.3f %8.3f   %8.3f %8.3f\n", name, p.mean, p.stddev, r.mean, r.stddev);
  };
  std::printf("%-34s %17s   %17s\n", "", "paper", "robust");
  std::printf("%-34s %8s %8s   %8s %8s\n", "", "mean", "std", "mean", "std");
  row("corner magnitude error (deg)", paper.magnitude_deg, robust.magnitude_deg);
  row("side orientation error (deg)", paper.orientation_deg, robust.orientation_deg);
  row("corner position error X (mm)", paper.x_mm, robust.x_mm);
  row("corner position error Y (mm)", paper.y_mm, robust.y_mm);
  row("MS-GT corner distance (mm)", paper.distance_mm, robust.distance_mm);
  std::printf("%-34s %17.2f   %17.2f\n", "max corner distance (mm)", paper.max_distance_mm,
              robust.max_distance_mm);
  std::printf("%-34s %16.2f%%   %16.2f%%\n", "recall", 100.0 * paper.recall(), 100.0 * robust.recall());
  std::printf("%-34s %16.2f%%   %16.2f%%\n", "false corners (of reported)", 100.0 * paper.false_rate(),
              100.0 * robust.false_rate());
  std::printf("%-34s %8d/%-8d   %8d/%-8d\n", "found / truth corners", paper.matched,
              paper.truth_corners, robust.matched, robust.truth_corners);
  std::printf("%-34s %17d   %17d\n", "false / reported corners", paper.false_corners, robust.false_corners);
  std::printf("%-34s %17d   %17d\n", "don't-care truth corners", paper.dont_care, robust.dont_care);
  std::printf("%-34s %17d   %17d\n", "reported, matching don't-care", paper.ignored, robust.ignored);
}

const bool registered = register_command(
    "eval2d", "Evaluate 2D corner detection on simulated layer scans (paper Table 1 protocol)",
    [](CLI::App& app) -> std::function<int()> {
      auto opt = std::make_shared<Options>();
      app.add_option("--seed", opt->seed, "Seed of the simulated set")->capture_default_str();
      app.add_option("--count", opt->count, "Number of simulated scans")
          ->capture_default_str()
          ->check(CLI::Range(1, 1000000));
      app.add_flag("--json", opt->json, "Print the result as JSON");
      return [opt]() {
        sim::LayerScanSetConfig set;
        set.seed = opt->seed;
        set.count = opt->count;
        const auto paper_cfg = algo::LayerScanConfig::for_method(algo::SegmentationMethod::kPaper);
        const auto robust_cfg = algo::LayerScanConfig::for_method(algo::SegmentationMethod::kRobust);
        sim::CornerEvalConfig strict;
        strict.boundary_band_mm = 0.0;
        strict.min_beams = 0;
        strict.max_incidence_deg = 90.0;
        sim::CornerEvaluator paper, robust, paper_strict(strict), robust_strict(strict);
        algo::ScanLineWorkspace ws;
        algo::LayerScanResult rp, rr;
        for (int i = 0; i < set.count; ++i) {
          const auto s = sim::simulate_layer_scan(set, i);
          algo::analyse_layer_scan(s.scan, paper_cfg, ws, rp);
          algo::analyse_layer_scan(s.scan, robust_cfg, ws, rr);
          paper.add(s.corners, rp.corners);
          robust.add(s.corners, rr.corners);
          paper_strict.add(s.corners, rp.corners);
          robust_strict.add(s.corners, rr.corners);
        }
        if (opt->json) {
          std::cout << io::eval2d_json(set, sim::CornerEvalConfig{}, paper.result(), robust.result(),
                                       paper_strict.result(), robust_strict.result())
                           .dump(2)
                    << "\n";
        } else {
          std::printf(
              "eval2d: %d simulated LMS200 layer scans (seed %llu); don't care: shorter side within "
              "%.0f mm of %.0f mm, a side hit by < %d beams or seen at > %.0f deg incidence\n",
              set.count, static_cast<unsigned long long>(set.seed),
              sim::CornerEvalConfig{}.boundary_band_mm, sim::CornerEvalConfig{}.min_seen_mm,
              sim::CornerEvalConfig{}.min_beams, sim::CornerEvalConfig{}.max_incidence_deg);
          print_table(paper.result(), robust.result());
          std::printf("\nstrict (no don't-care corners):\n");
          print_table(paper_strict.result(), robust_strict.result());
        }
        return kExitOk;
      };
    });

}  // namespace

}  // namespace depal::cli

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
  std::printf("%-34s %16.2f%%   %16.2f%%\n", "recall", 100.0 * paper.recall(),
              100.0 * robust.recall());
  std::printf("%-34s %16.2f%%   %16.2f%%\n", "false corners (of reported)",
              100.0 * paper.false_rate(), 100.0 * robust.false_rate());
  const auto count = [&](const char* name, int p, int r) {
    std::printf("%-34s %17d   %17d\n", name, p, r);
  };
  std::printf("%-34s %8d/%-8d   %8d/%-8d\n", "found / counted truth corners", paper.matched,
              paper.truth_corners, robust.matched, robust.truth_corners);
  count("false / reported corners", paper.false_corners, robust.false_corners);
  count("  of which on a short-side corner", paper.false_short_side, robust.false_short_side);
  count("excluded: short side (not corners)", paper.short_side, robust.short_side);
  count("excluded: side < min beams", paper.few_beams, robust.few_beams);
  count("excluded: boundary band", paper.boundary_band, robust.boundary_band);
  count("reported on side < min beams", paper.ignored_few_beams, robust.ignored_few_beams);
  count("reported on boundary band", paper.ignored_boundary_band, robust.ignored_boundary_band);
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
        const auto robust_cfg =
            algo::LayerScanConfig::for_method(algo::SegmentationMethod::kRobust);
        sim::CornerEvalConfig strict;
        strict.boundary_band_mm = 0.0;
        strict.min_beams = 0;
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
          std::cout << io::eval2d_json(set, sim::CornerEvalConfig{}, paper.result(),
                                       robust.result(), paper_strict.result(),
                                       robust_strict.result())
                           .dump(2)
                    << "\n";
        } else {
          const sim::CornerEvalConfig e;
          std::printf(
              "eval2d: %d simulated LMS200 layer scans (seed %llu); counted: truth corners with "
              "both sides seen >= %.0f mm + %.0f mm by >= %d observing beams each; don't care: a "
              "side within %.0f mm of %.0f mm or observed by < %d beams\n",
              set.count, static_cast<unsigned long long>(set.seed), e.min_seen_mm,
              e.boundary_band_mm, e.min_beams, e.boundary_band_mm, e.min_seen_mm, e.min_beams);
          print_table(paper.result(), robust.result());
          std::printf(
              "\nstrict (no don't-care corners: every corner with both sides seen >= 60 mm):\n");
          print_table(paper_strict.result(), robust_strict.result());
        }
        return kExitOk;
      };
    });

}  // namespace

}  // namespace depal::cli

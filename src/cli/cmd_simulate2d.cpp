// depal simulate2d: simulated LMS200 layer scans of layered pallets (SCAN.csv) and truth.json.

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "depal/interfaces/scan2d_json.hpp"
#include "depal/interfaces/scan_csv.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::cli {

namespace {

struct Options {
  std::string out_dir;
  std::uint64_t seed = 1;
  int count = 10;
};

const bool registered = register_command(
    "simulate2d", "Simulate LMS200 layer scans of layered pallets (SCAN.csv files + truth.json)",
    [](CLI::App& app) -> std::function<int()> {
      auto opt = std::make_shared<Options>();
      app.add_option("--out-dir", opt->out_dir, "Output folder")->required();
      app.add_option("--seed", opt->seed, "Seed")->capture_default_str();
      app.add_option("--count", opt->count, "Number of scans")
          ->capture_default_str()
          ->check(CLI::Range(1, 1000000));
      return [opt]() {
        sim::LayerScanSetConfig set;
        set.seed = opt->seed;
        set.count = opt->count;
        nlohmann::json scans = nlohmann::json::array();
        const std::filesystem::path dir(opt->out_dir);
        for (int i = 0; i < set.count; ++i) {
          const auto s = sim::simulate_layer_scan(set, i);
          char name[32];
          std::snprintf(name, sizeof name, "scan_%04d.csv", i);
          io::write_scan_csv((dir / name).string(), s.scan);
          scans.push_back(io::layer_sample_json(s, name));
        }
        const nlohmann::json truth = {
            {"seed", set.seed},
            {"count", set.count},
            {"frame", "sensor: x along the 0-degree beam, y toward positive angles, z up; mm, deg"},
            {"lms", {{"start_angle_deg", set.lms.start_angle_deg},
                     {"step_deg", set.lms.step_deg},
                     {"beam_count", set.lms.beam_count},
                     {"resolution_mm", set.lms.resolution_mm},
                     {"random_error_mm", set.lms.random_error_mm},
                     {"beam_divergence_deg", set.lms.beam_divergence_deg}}},
            {"scans", scans}};
        io::write_file_atomic((dir / "truth.json").string(), truth.dump(2) + "\n");
        std::cout << "simulate2d: wrote " << set.count << " scans and truth.json to " << dir.string()
                  << "\n";
        return kExitOk;
      };
    });

}  // namespace

}  // namespace depal::cli

// depal scan2d: the 2D layer-mode perception (segments, corners, grasp points) of SCAN.csv files.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "command.hpp"
#include "depal/interfaces/scan2d_json.hpp"
#include "depal/interfaces/scan2d_svg.hpp"
#include "depal/interfaces/scan_csv.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::cli {

namespace {

struct Options {
  std::vector<std::string> inputs;
  bool json = false;
  std::string out_dir;
  std::string method = "robust";
  std::string box;
  bool svg = false;
  int repeat = 0;
};

Vec3 parse_box(const std::string& text) {
  const auto fields = io::split(text, ',');
  Vec3 b;
  if (fields.size() != 3) throw std::invalid_argument("--box expects L,W,H in mm, got '" + text + "'");
  for (int i = 0; i < 3; ++i) {
    const auto v = io::parse_double(fields[static_cast<size_t>(i)]);
    if (!v || !std::isfinite(*v) || *v <= 0.0)
      throw std::invalid_argument("--box expects three positive numbers L,W,H in mm, got '" + text + "'");
    b[i] = *v;
  }
  return b;
}

const bool registered = register_command(
    "scan2d", "2D layer perception of SCAN.csv files: segments, convex box corners, grasp points",
    [](CLI::App& app) -> std::function<int()> {
      auto opt = std::make_shared<Options>();
      app.add_option("scans", opt->inputs, "SCAN.csv files")->required();
      auto* json = app.add_flag("--json", opt->json, "Print the result of the one input as JSON");
      auto* out = app.add_option("--out-dir", opt->out_dir, "Write DIR/<stem>.json per input");
      json->excludes(out);
      app.add_option("--method", opt->method, "paper or robust")
          ->capture_default_str()
          ->check(CLI::IsMember({"paper", "robust"}));
      app.add_option("--box", opt->box, "Box size L,W,H (mm): adds the grasp points");
      app.add_flag("--svg", opt->svg, "With --out-dir: also write DIR/<stem>.svg");
      app.add_option("--repeat", opt->repeat, "Run the core N times and report timing_us")
          ->check(CLI::Range(1, 1000000));
      return [opt]() {
        if (!opt->json && opt->out_dir.empty())
          throw std::invalid_argument("scan2d: give --json (one input) or --out-dir DIR");
        if (opt->json && opt->inputs.size() != 1)
          throw std::invalid_argument("scan2d: --json takes exactly one input");
        if (opt->svg && opt->out_dir.empty())
          throw std::invalid_argument("scan2d: --svg needs --out-dir");
        const auto method = io::parse_method(opt->method);
        const auto cfg = algo::LayerScanConfig::for_method(method);
        std::optional<algo::GraspConfig> grasp;
        if (!opt->box.empty()) {
          grasp.emplace();
          grasp->box_size_mm = parse_box(opt->box);
        }
        // Read everything first: a bad file fails the run before any output is written.
        std::vector<PolarScan> scans;
        for (const auto& path : opt->inputs) scans.push_back(io::read_scan_csv(path));
        algo::ScanLineWorkspace ws;
        for (size_t k = 0; k < scans.size(); ++k) {
          algo::LayerScanResult r;
          algo::analyse_layer_scan(scans[k], cfg, ws, r);
          std::vector<algo::GraspPlan> plans;
          if (grasp)
            for (const auto& c : r.corners) plans.push_back(algo::plan_grasp(c, *grasp));
          nlohmann::json doc = io::scan2d_result_json(r, method, grasp ? &plans : nullptr);
          doc["input"] = opt->inputs[k];
          if (opt->repeat > 0) {
            std::vector<double> us;
            algo::LayerScanResult rr;
            for (int i = 0; i < opt->repeat; ++i) {
              algo::analyse_layer_scan(scans[k], cfg, ws, rr);
              us.push_back(rr.total_us);
            }
            std::sort(us.begin(), us.end());
            doc["timing_us"] = {{"median", us[us.size() / 2]}, {"min", us.front()}, {"max", us.back()}};
          }
          if (opt->json) {
            std::cout << doc.dump(2) << "\n";
            continue;
          }
          const std::string stem = std::filesystem::path(opt->inputs[k]).stem().string();
          const std::filesystem::path dir(opt->out_dir);
          io::write_file_atomic((dir / (stem + ".json")).string(), doc.dump(2) + "\n");
          if (opt->svg)
            io::write_file_atomic((dir / (stem + ".svg")).string(),
                                  io::scan2d_svg(scans[k], r, grasp ? &plans : nullptr));
        }
        return kExitOk;
      };
    });

}  // namespace

}  // namespace depal::cli

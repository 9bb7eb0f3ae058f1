// depal detect: verified box poses and the grasp choice from organized clouds (paper 000, 3D
// mode), as result JSON (stdout or one file per cloud) and optional overlays (docs/detect3d.md).

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.hpp"
#include "depal/interfaces/detect_json.hpp"
#include "depal/interfaces/error.hpp"
#include "depal/interfaces/models_json.hpp"
#include "depal/interfaces/pcd.hpp"
#include "depal/interfaces/text.hpp"
#include "depal/interfaces/up_option.hpp"
#include "depal/sim/label_boundary.hpp"

namespace depal::cli {

namespace {

struct Options {
  std::vector<std::string> clouds;
  std::string models;
  bool json = false;
  std::string out_dir;
  std::string up;
  std::string sensor = "sweep";
  bool png = false;
  bool mosd_labels = false;
  int repeat = 1;
};

nlohmann::json detect_one(const std::string& path, const algo::ModelDatabase& db, const Options& o,
                          const io::UpOption& up) {
  const std::string bytes = io::read_file(path);
  const io::PcdCloud raw = io::parse_pcd_raw(bytes, path);
  const OrganizedCloud cloud = io::parse_pcd(bytes, path);
  const io::UpFrame frame = io::resolve_up(cloud, up, path);
  algo::Detect3dConfig config =
      o.sensor == "camera" ? algo::Detect3dConfig::camera() : algo::Detect3dConfig::sweep();
  config.up_cloud = frame.up;
  // Rays from the PCD's VIEWPOINT (metres): the camera centre, or a point of the sweep's path
  // (the path runs along the rows; without a VIEWPOINT the sweep's rays are taken parallel).
  const Vec3 vp =
      1000.0 * Vec3(raw.header.viewpoint[0], raw.header.viewpoint[1], raw.header.viewpoint[2]);
  if (o.sensor == "camera") {
    config.rays_cloud = algo::SensorRays::central(vp);
  } else if (vp.norm() > 0.0) {
    if (const auto motion = algo::row_direction(cloud))
      config.rays_cloud = algo::SensorRays::swept(vp, *motion);
  }
  algo::Detect3dResult result;
  std::vector<double> times;
  for (int i = 0; i < o.repeat; ++i) {
    result = algo::detect_boxes(cloud, db, config);
    times.push_back(result.timing.total);
  }
  nlohmann::json j = io::detection_json(result, db);
  j["cloud"] = path;
  j["width"] = cloud.width;
  j["height"] = cloud.height;
  j["up"] = {frame.up.x(), frame.up.y(), frame.up.z()};
  j["sensor"] = o.sensor;
  if (o.mosd_labels) {
    if (cloud.label.empty())
      throw io::InputError(path, 0, "--mosd-labels: the PCD has no label field");
    const sim::LabelBoundaryScore s = sim::score_vertices_on_labels(cloud, result.vertices, 3.0);
    j["label_boundary"] = {{"vertices", s.vertices},
                           {"near", s.near},
                           {"fraction", s.fraction()},
                           {"near_shadowed", s.near_shadowed},
                           {"fraction_shadowed", s.fraction_shadowed()},
                           {"inside_object", s.inside_object},
                           {"radius_px", 3},
                           {"max_shadow_px", sim::kDefaultMaxShadowPx}};
    std::cerr << path << ": " << s.near << " of " << s.vertices
              << " vertices within 3 px of a label boundary, " << s.near_shadowed
              << " counting camera shadows\n";
  }
  if (o.repeat > 1) {
    std::sort(times.begin(), times.end());
    j["timing_ms"] = {
        {"median", times[times.size() / 2]}, {"min", times.front()}, {"max", times.back()}};
  }
  if (!o.out_dir.empty()) {
    const std::string stem = std::filesystem::path(path).stem().string();
    io::write_file_atomic(o.out_dir + "/" + stem + ".json", j.dump(2) + "\n");
    if (o.png) {
      io::Image img = io::detection_overlay(result);
      if (o.mosd_labels) io::draw_label_score(img, cloud, result.vertices, 3.0);
      io::write_png(o.out_dir + "/" + stem + ".png", img);
    }
  }
  return j;
}

int run_detect(const Options& o) {
  if (o.json == !o.out_dir.empty())
    throw std::invalid_argument("give exactly one of --json and --out-dir");
  if (o.png && o.out_dir.empty()) throw std::invalid_argument("--png needs --out-dir");
  if (o.repeat < 1 || o.repeat > 1000) throw std::invalid_argument("--repeat must be in 1..1000");
  if (!o.out_dir.empty() && !std::filesystem::is_directory(o.out_dir))
    throw std::invalid_argument("--out-dir " + o.out_dir + " is not a directory");
  const io::UpOption up = o.up.empty() ? io::UpOption{} : io::parse_up_option(o.up);
  const auto models = io::read_models_json(o.models);
  const algo::ModelDatabase db = algo::build_model_database(models);
  nlohmann::json all = nlohmann::json::array();
  int boxes = 0;
  for (const std::string& path : o.clouds) {
    nlohmann::json j = detect_one(path, db, o, up);
    boxes += static_cast<int>(j["boxes"].size());
    all.push_back(std::move(j));
  }
  if (o.json)
    std::cout << (all.size() == 1 ? all[0] : nlohmann::json{{"results", all}}).dump(2) << "\n";
  std::cerr << "depal detect: " << o.clouds.size() << " cloud(s), " << boxes
            << " verified box(es)\n";
  return kExitOk;
}

const bool registered = register_command(
    "detect", "Verified box poses and the box to pick from organized 3D clouds (PCD)",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("clouds", o->clouds, "Organized PCD files (metres)")
          ->required()
          ->check(CLI::ExistingFile);
      app.add_option("--models", o->models, "MODELS.json with the box types")
          ->required()
          ->check(CLI::ExistingFile);
      app.add_flag("--json", o->json, "Print the result JSON to stdout");
      app.add_option("--out-dir", o->out_dir, "Write DIR/<stem>.json (and .png) per cloud");
      app.add_option("--up", o->up,
                     "Up direction in the cloud frame: X,Y,Z or auto (default 0,0,1)");
      app.add_option("--sensor", o->sensor,
                     "sweep: parallel rays along -up; camera: rays from the PCD VIEWPOINT")
          ->check(CLI::IsMember({"sweep", "camera"}));
      app.add_flag("--png", o->png, "Also write an overlay PNG per cloud (needs --out-dir)");
      app.add_flag("--mosd-labels", o->mosd_labels,
                   "Score the vertices against the PCD's mOSD labels (label_boundary in the JSON)");
      app.add_option("--repeat", o->repeat, "Run N times and report timing_ms {median, min, max}");
      return [o] { return run_detect(*o); };
    });

}  // namespace

}  // namespace depal::cli

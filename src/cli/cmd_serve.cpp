// depal serve: the robot-controller TCP server (protocol in docs/server.md).

#include <iostream>
#include <memory>

#include "command.hpp"
#include "depal/interfaces/cell_json.hpp"
#include "depal/interfaces/models_json.hpp"
#include "depal/interfaces/pick_log.hpp"
#include "depal/interfaces/robot_server.hpp"
#include "depal/interfaces/scene_json.hpp"
#include "perception.hpp"

namespace depal::cli {

namespace {

// Without --scene there is no sensor behind the server: every PICK asks for a human. This is for
// commissioning a robot program (connection, token, error handling) without a cell.
class NoCell : public cell::PickService {
 public:
  cell::NextPick next_pick() override {
    ++counters_.interventions;
    return cell::HumanIntervention{"no cell attached (depal serve was started without --scene)"};
  }
  void report_result(std::uint64_t, bool, std::optional<double>) override {}
  cell::PickCounters status() const override { return counters_; }

 private:
  cell::PickCounters counters_;
};

struct ServeOptions {
  std::string host = "127.0.0.1";
  int port = -1;
  std::string token;
  std::string cell;
  std::string scene;
  std::string mode;
  std::string models;
  std::string perception = "real";
  std::uint64_t seed = 1;
  std::string db;
  int max_clients = 16;
  double idle_timeout_s = 300.0;
};

bool is_loopback(const std::string& host) {
  return host == "::1" || host.rfind("127.", 0) == 0;
}

int run_serve(const ServeOptions& o) {
  if (o.port < 0 || o.port > 65535) throw std::invalid_argument("--port must be 0..65535");
  if (o.max_clients < 1) throw std::invalid_argument("--max-clients must be at least 1");
  if (!(o.idle_timeout_s > 0.0 && o.idle_timeout_s <= 86400.0))
    throw std::invalid_argument("--idle-timeout must be in (0, 86400] s");
  const bool simulated = !o.scene.empty();
  if (simulated != !o.mode.empty()) throw std::invalid_argument("--scene and --mode go together");
  if (!simulated && !(o.cell.empty() && o.models.empty()))
    throw std::invalid_argument("--cell and --models need --scene");
  std::unique_ptr<cell::PickService> cell;
  if (simulated) {
    const sim::PalletMode mode = sim::parse_pallet_mode(o.mode);
    const sim::Scene scene = io::read_scene_json(o.scene);
    // As `depal run`: without CELL.json the pallet parameters come from the scene.
    const cell::CellConfig config =
        o.cell.empty() ? sim::fit_cell_to_scene(cell::CellConfig::paper_setup(), scene, mode)
                       : io::read_cell_json(o.cell);
    const auto perception =
        make_perception(o.perception, o.models.empty() ? std::vector<algo::BoxModel>{}
                                                       : io::read_models_json(o.models));
    cell = std::make_unique<sim::SimCellService>(
        sim::make_sim_run(mode, config, scene, sim::CellTruth::from(config), perception, o.seed));
  } else {
    cell = std::make_unique<NoCell>();
  }
  std::unique_ptr<io::PickLog> log;
  if (!o.db.empty()) log = std::make_unique<io::PickLog>(o.db);
  io::robot::PickDesk desk(*cell, log.get(), DEPAL_VERSION);

  io::robot::ServerConfig config;
  config.host = o.host;
  config.port = static_cast<std::uint16_t>(o.port);
  config.session.token = o.token;
  config.max_clients = o.max_clients;
  config.idle_timeout = std::chrono::milliseconds(static_cast<long long>(o.idle_timeout_s * 1e3));
  config.stop_on_signals = true;
  io::robot::RobotServer server(desk, config);
  if (!is_loopback(o.host) && o.token.empty())
    std::cerr << "depal serve: warning: listening on " << o.host << " without --token\n";
  // The first line tells a supervising program (or a test) the port actually bound.
  std::cout << "depal serve: listening on " << o.host << ":" << server.port()
            << (o.token.empty() ? " (no token)" : " (token required)") << ", pick log "
            << (o.db.empty() ? "off" : o.db)
            << (simulated ? ", simulated " + o.mode + " cell" : ", no cell") << std::endl;
  server.run();
  std::cout << "depal serve: stopped; " << desk.status() << std::flush;
  return kExitOk;
}

const bool registered = register_command(
    "serve", "TCP server for a robot controller (PICK / RESULT / STATUS line protocol)",
    [](CLI::App& app) -> std::function<int()> {
      auto o = std::make_shared<ServeOptions>();
      app.add_option("--host", o->host, "address to listen on (default loopback 127.0.0.1)");
      app.add_option("--port", o->port, "TCP port (0 = any free port, printed at start)")
          ->required();
      app.add_option("--token", o->token, "shared secret the robot must send with HELLO");
      app.add_option("--scene", o->scene, "SCENE.json: simulate the sensor and this pallet");
      app.add_option("--mode", o->mode, "layer2d (paper 001) or sweep3d (paper 000), with --scene");
      app.add_option("--cell", o->cell,
                     "CELL.json (default: the papers' set-up fitted to the scene)");
      app.add_option("--models", o->models, "MODELS.json: box models for the 3D detector");
      app.add_option("--perception", o->perception,
                     "real (the detectors) or oracle (simulator ground truth), with --scene");
      app.add_option("--seed", o->seed, "sensor noise seed of the simulation (default 1)");
      app.add_option("--db", o->db, "pick log (SQLite); a restart with the same file resumes");
      app.add_option("--max-clients", o->max_clients, "connections at a time (default 16)");
      app.add_option("--idle-timeout", o->idle_timeout_s,
                     "seconds without a complete line before a connection is closed (300)");
      return [o] { return run_serve(*o); };
    });

}  // namespace

}  // namespace depal::cli

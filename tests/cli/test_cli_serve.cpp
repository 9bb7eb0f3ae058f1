// depal serve and depal log as a robot sees them: a child process on a free loopback port.

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "depal/interfaces/pick_log.hpp"
#include "depal/interfaces/robot_protocol.hpp"
#include "depal/interfaces/text.hpp"
#include "support/child_process.hpp"
#include "support/line_client.hpp"
#include "support/shared_data.hpp"
#include "support/temp_db.hpp"

namespace depal::test {
namespace {

namespace fs = std::filesystem;

// Starts `depal serve --port 0 <args>` and reads the port from its first line.
struct Server {
  explicit Server(const std::vector<std::string>& args) : child(argv(args)) {
    const std::string first = child.line().value_or("");
    const size_t colon = first.find("127.0.0.1:");
    if (colon != std::string::npos)
      port = static_cast<std::uint16_t>(std::stoi(first.substr(colon + 10)));
  }
  static std::vector<std::string> argv(const std::vector<std::string>& args) {
    std::vector<std::string> v = {cli_path(), "serve", "--port", "0"};
    v.insert(v.end(), args.begin(), args.end());
    return v;
  }
  ChildProcess child;
  std::uint16_t port = 0;
};

std::string run_capture(const std::string& cmd, int* rc) {
  const fs::path out =
      fs::temp_directory_path() / ("depal_cli_serve_" + std::to_string(::getpid()));
  *rc = run_shell(cmd + " > " + out.string() + " 2>&1");
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  fs::remove(out);
  return ss.str();
}

TEST(CliServe, ServesLogsAndStopsOnSigterm) {
  TempDb db("cli_serve");
  {
    Server s({"--db", db.path.string(), "--token", "t0k", "--idle-timeout", "5"});
    ASSERT_NE(s.port, 0) << "no port line";
    LineClient robot(s.port);
    EXPECT_EQ(robot.ask("STATUS"), "ERR 401 send HELLO <token> first");
    EXPECT_EQ(robot.ask("HELLO t0k").substr(0, 9), "OK depal ");
    EXPECT_EQ(robot.ask("PICK"),
              "HUMAN no cell attached (depal serve was started without --scene)");
    EXPECT_EQ(robot.ask("RESULT 1 OK").substr(0, 8), "ERR 404 ");
    EXPECT_EQ(robot.ask("STATUS"), "STATUS picked=0 failed=0 interventions=1");
    EXPECT_EQ(robot.ask("QUIT"), "BYE");
    s.child.kill(SIGTERM);
    const int status = s.child.wait();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
    EXPECT_EQ(s.child.line().value_or("").substr(0, 20), "depal serve: stopped");
  }
  int rc = 0;
  const std::string out = run_capture(cli_path() + " log --json --db " + db.path.string(), &rc);
  ASSERT_EQ(rc, 0) << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(j.at("interventions"), 1);
  const auto& r = j.at("records");
  ASSERT_EQ(r.size(), 3u) << out;  // start, human, refusal (404); the 401 is not a command
  EXPECT_EQ(r[0].at("kind"), "start");
  EXPECT_EQ(r[1].at("kind"), "human");
  EXPECT_EQ(r[2].at("kind"), "refusal");
  EXPECT_EQ(r[2].at("code"), 404);
  EXPECT_EQ(r[2].at("session"), 1);
  const std::string text = run_capture(cli_path() + " log --db " + db.path.string(), &rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(text.find("3 records; picked=0 failed=0 interventions=1"), std::string::npos) << text;
}

TEST(CliServe, RefusesBadOptionsAndFiles) {
  int rc = 0;
  run_capture(cli_path() + " serve", &rc);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(run_capture(cli_path() + " serve --port 70000", &rc).find("--port"), std::string::npos);
  EXPECT_EQ(rc, 2);
  run_capture(cli_path() + " serve --port 0 --host 'not an address'", &rc);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(run_capture(cli_path() + " serve --port 0 --scene x.json", &rc).find("--mode"),
            std::string::npos);
  EXPECT_EQ(rc, 2);
  run_capture(cli_path() + " serve --port 0 --cell x.json", &rc);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(
      run_capture(cli_path() + " serve --port 0 --mode layer2d --scene /nonexistent.json", &rc)
          .find("/nonexistent.json"),
      std::string::npos);
  EXPECT_EQ(rc, 2);
  TempDb db("cli_serve_bad");
  std::ofstream(db.path) << "not a database, just a text file with enough bytes in it\n";
  const std::string msg = run_capture(cli_path() + " serve --port 0 --db " + db.path.string(), &rc);
  EXPECT_EQ(rc, 2) << msg;
  EXPECT_NE(msg.find(db.path.string()), std::string::npos) << msg;
  db.clear();
  run_capture(cli_path() + " log --db " + db.path.string(), &rc);
  EXPECT_EQ(rc, 2);
  EXPECT_FALSE(fs::exists(db.path));  // depal log never creates a log
}

// A random layered pallet written by `depal simulate-pallet` into a fresh folder.
struct SimulatedPallet {
  fs::path dir;
  fs::path scene;
  explicit SimulatedPallet(const std::string& name, int seed) {
    dir = fs::temp_directory_path() / ("depal_cli_serve_" + name + std::to_string(::getpid()));
    fs::create_directories(dir);
    scene = dir / "SCENE.json";
    EXPECT_EQ(run_shell(cli_path() + " simulate-pallet --mode layer2d --seed " +
                        std::to_string(seed) + " --out " + scene.string() + " > /dev/null"),
              0);
  }
  ~SimulatedPallet() { fs::remove_all(dir); }
  std::vector<std::string> serve_args() const {
    return {"--scene", scene.string(), "--mode", "layer2d"};  // real perception (default)
  }
};

// `PICK <id> X Y Z A B C` -> id and the position.
std::pair<std::uint64_t, Eigen::Vector3d> pick_of(const std::string& reply) {
  const auto f = io::split(reply, ' ');
  if (f.size() != 8 || f[0] != "PICK") return {0, Eigen::Vector3d::Zero()};
  const auto num = [&](size_t i) { return io::parse_double(f[i]).value_or(NAN); };
  return {static_cast<std::uint64_t>(io::parse_int(f[1]).value_or(0)),
          Eigen::Vector3d(num(2), num(3), num(4))};
}

// The whole cell through the socket: a robot written here unloads a simulated pallet, and the
// grasps are those of `depal run` on the same scene (same flow, same seed): the distances between
// successive grasp points agree (they do not depend on T_base_pallet), and every box is picked.
TEST(CliServe, UnloadsASimulatedPalletThroughTheSocket) {
  SimulatedPallet pallet("unload", 5);
  int rc = 0;
  const auto run = nlohmann::json::parse(
      run_capture(cli_path() + " run --json --mode layer2d --scene " +
                      pallet.scene.string(),
                  &rc));
  ASSERT_EQ(rc, 0);
  ASSERT_TRUE(run.at("left").empty());
  const auto& expected = run.at("picks");
  ASSERT_GE(expected.size(), 4u);

  auto args = pallet.serve_args();
  args.insert(args.end(), {"--token", "k3y"});
  Server s(args);
  ASSERT_NE(s.port, 0);
  LineClient robot(s.port);
  EXPECT_EQ(robot.ask("HELLO k3y").substr(0, 9), "OK depal ");
  std::vector<Eigen::Vector3d> grasps;
  std::string reply;
  for (int step = 0; step < 200; ++step) {
    reply = robot.ask("PICK");
    const auto [id, p] = pick_of(reply);
    if (id == 0) break;
    grasps.push_back(p);
    EXPECT_EQ(robot.ask("RESULT " + std::to_string(id) + " OK 75.5"), "OK");
  }
  EXPECT_EQ(reply, "EMPTY");
  ASSERT_EQ(grasps.size(), expected.size());
  for (size_t i = 1; i < grasps.size(); ++i) {
    const auto& a = expected[i - 1].at("grasp").at("position_mm");
    const auto& b = expected[i].at("grasp").at("position_mm");
    const Eigen::Vector3d d(b[0].get<double>() - a[0].get<double>(),
                            b[1].get<double>() - a[1].get<double>(),
                            b[2].get<double>() - a[2].get<double>());
    EXPECT_NEAR((grasps[i] - grasps[i - 1]).norm(), d.norm(), 0.01) << "pick " << i + 1;
  }
  EXPECT_EQ(robot.ask("STATUS"),
            "STATUS picked=" + std::to_string(grasps.size()) + " failed=0 interventions=0");
}

// SIGKILL while the robot is unloading: every pick and result the robot saw acknowledged is in
// the log with the pose as sent (and at most the one request in flight more), and a restart with
// the same log continues the ids and counters.
TEST(CliServe, KillNineLosesNoAcknowledgedPick) {
  SimulatedPallet pallet("kill", 8);
  TempDb db("cli_serve_kill");
  std::vector<std::string> picks;      // acknowledged PICK replies
  std::vector<std::uint64_t> results;  // ids whose RESULT was acknowledged
  bool cut = false;
  {
    auto args = pallet.serve_args();
    args.insert(args.end(), {"--db", db.path.string()});
    Server s(args);
    ASSERT_NE(s.port, 0);
    std::atomic<int> acknowledged{0};
    std::thread robot([&] {
      LineClient c(s.port, 3000);
      const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (std::chrono::steady_clock::now() < end) {
        const std::string r = c.ask("PICK");
        if (r == "EMPTY") continue;  // done before the kill: keep asking until it comes
        const auto [id, p] = pick_of(r);
        if (id == 0) {
          cut = r.empty();
          return;
        }
        picks.push_back(r);
        if (c.ask("RESULT " + std::to_string(id) + " OK") != "OK") {
          cut = true;
          return;
        }
        results.push_back(id);
        ++acknowledged;
      }
    });
    // Kill it in the middle of the third cycle or later.
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (acknowledged < 3 && std::chrono::steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    s.child.kill(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(s.child.wait()));
    robot.join();
  }
  ASSERT_TRUE(cut) << "the server was not killed mid-run";
  ASSERT_GE(results.size(), 3u);
  std::uint64_t last_id = 0;
  size_t results_logged = 0;  // may include the one in flight when the kill came
  {
    const io::PickLog log(db.path.string(), false);
    std::map<std::uint64_t, std::string> logged_picks;
    std::set<std::uint64_t> logged_results;
    for (const auto& r : log.read_all()) {
      if (r.kind == io::LogKind::kPick && r.pick_id && r.pose)
        logged_picks[*r.pick_id] =
            "PICK " + std::to_string(*r.pick_id) + " " + io::robot::format_kuka_pose(*r.pose);
      if (r.kind == io::LogKind::kResult && r.pick_id) logged_results.insert(*r.pick_id);
    }
    for (const std::string& p : picks) EXPECT_EQ(logged_picks[pick_of(p).first], p);
    for (const std::uint64_t id : results) EXPECT_TRUE(logged_results.count(id)) << id;
    EXPECT_LE(logged_picks.size() + logged_results.size(), picks.size() + results.size() + 1);
    last_id = log.resume().last_pick_id;
    results_logged = logged_results.size();
  }
  EXPECT_GE(last_id, picks.size());
  // The restarted server simulates the pallet afresh but continues the log.
  auto args = pallet.serve_args();
  args.insert(args.end(), {"--db", db.path.string()});
  Server again(args);
  LineClient robot(again.port);
  EXPECT_EQ(robot.ask("STATUS"),
            "STATUS picked=" + std::to_string(results_logged) + " failed=0 interventions=0");
  EXPECT_EQ(pick_of(robot.ask("PICK")).first, last_id + 1);
}

}  // namespace
}  // namespace depal::test

// depal serve and depal log as a robot sees them: a child process on a free loopback port.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "depal/interfaces/pick_log.hpp"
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

// SIGKILL while the robot is working: every reply the robot received is in the log (and at most
// the one request in progress more), and a restart with the same log continues the counters.
TEST(CliServe, KillNineLosesNoAcknowledgedRecord) {
  TempDb db("cli_serve_kill");
  int acknowledged = 0;
  bool cut = false;
  {
    Server s({"--db", db.path.string()});
    ASSERT_NE(s.port, 0);
    std::thread robot([&] {
      LineClient c(s.port, 3000);
      const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (std::chrono::steady_clock::now() < end) {
        if (c.ask("PICK").rfind("HUMAN ", 0) != 0) {
          cut = true;
          return;
        }
        ++acknowledged;
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    s.child.kill(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(s.child.wait()));
    robot.join();
  }
  ASSERT_TRUE(cut) << "the server was not killed mid-run";
  ASSERT_GT(acknowledged, 0);
  std::uint64_t logged = 0;
  {
    const io::PickLog log(db.path.string(), false);
    logged = log.resume().counters.interventions;
  }
  EXPECT_GE(logged, static_cast<std::uint64_t>(acknowledged));
  EXPECT_LE(logged, static_cast<std::uint64_t>(acknowledged) + 1);
  Server again({"--db", db.path.string()});
  LineClient robot(again.port);
  EXPECT_EQ(robot.ask("STATUS"),
            "STATUS picked=0 failed=0 interventions=" + std::to_string(logged));
}

}  // namespace
}  // namespace depal::test

#include <gtest/gtest.h>

#include <random>
#include <thread>
#include <vector>

#include "depal/geometry/pose.hpp"
#include "depal/interfaces/robot_server.hpp"
#include "depal/interfaces/text.hpp"
#include "support/fake_pick_service.hpp"
#include "support/line_client.hpp"

namespace depal::io::robot {
namespace {

using test::LineClient;

// A server on a free loopback port, run on its own thread; stopped and joined on scope exit.
struct RunningServer {
  RunningServer(cell::PickService& cell, ServerConfig config)
      : desk(cell, nullptr, "test"),
        server(desk, std::move(config)),
        bound(server.port()),  // read before the server thread touches the acceptor
        thread([this] { server.run(); }) {}
  ~RunningServer() {
    server.stop();
    thread.join();
  }
  std::uint16_t port() const { return bound; }
  PickDesk desk;
  RobotServer server;
  std::uint16_t bound;
  std::thread thread;
};

ServerConfig config(int max_clients = 64, int idle_ms = 5000) {
  ServerConfig c;
  c.max_clients = max_clients;
  c.idle_timeout = std::chrono::milliseconds(idle_ms);
  return c;
}

// The robot's part: PICK until EMPTY, checking each pose against the cell's, reporting OK.
// Returns the number of boxes picked.
int unload(LineClient& robot, const test::FakePickService& cell, int max_steps) {
  int picked = 0;
  for (int step = 0; step < max_steps; ++step) {
    const std::string expected = cell.left() ? format_kuka_pose(to_wire_pose(cell.front())) : "";
    const std::string reply = robot.ask("PICK");
    if (reply == "EMPTY") return picked;
    const auto f = split(reply, ' ');
    if (f.size() != 8 || f[0] != "PICK") {
      ADD_FAILURE() << "unexpected reply '" << reply << "'";
      return picked;
    }
    EXPECT_EQ(reply.substr(reply.find(' ', 5) + 1), expected);
    EXPECT_EQ(robot.ask("RESULT " + std::string(f[1]) + " OK 70"), "OK");
    ++picked;
  }
  ADD_FAILURE() << "no EMPTY after " << max_steps << " picks";
  return picked;
}

TEST(RobotServer, UnloadsThePalletThroughTheSocket) {
  test::FakePickService cell(12);
  auto c = config();
  c.session.token = "s3cret";
  RunningServer s(cell, c);
  LineClient robot(s.port());
  ASSERT_TRUE(robot.connected());
  EXPECT_EQ(robot.ask("PICK"), "ERR 401 send HELLO <token> first");
  EXPECT_EQ(robot.ask("HELLO s3cret"), "OK depal test");
  EXPECT_EQ(unload(robot, cell, 50), 12);
  EXPECT_EQ(robot.ask("STATUS"), "STATUS picked=12 failed=0 interventions=0");
  EXPECT_EQ(robot.ask("QUIT"), "BYE");
  EXPECT_TRUE(robot.closed_by_server());
  EXPECT_EQ(cell.violations, 0);
}

// Lines a hostile or broken client might send; none may disturb anybody else.
std::string hostile_line(std::mt19937& rng, int i) {
  static const char* const kLines[] = {"PICK PICK",
                                       "RESULT",
                                       "RESULT 1",
                                       "RESULT -1 OK",
                                       "RESULT 18446744073709551616 OK",
                                       "RESULT 1 OK 1e999",
                                       "RESULT 1 OK nan",
                                       "RESULT 1 ok",
                                       "RESULT 99999 FAIL",
                                       "HELLO a b c",
                                       "HELLO",
                                       "HELLO wrong",
                                       "STATUS?",
                                       "QUIT now",
                                       "%s%s%s%n",
                                       "'; DROP TABLE events; --",
                                       "\x1b[2J\x1b[H",
                                       "PICK\r\r",
                                       "\t\t",
                                       "",
                                       " ",
                                       "GET / HTTP/1.1",
                                       "RESULT 1 OK 5 5"};
  const size_t n = sizeof kLines / sizeof kLines[0];
  if (i % 3 != 0) return kLines[static_cast<size_t>(i) % n];
  std::string junk(std::uniform_int_distribution<size_t>(1, 200)(rng), ' ');
  for (char& ch : junk) {
    ch = static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
    if (ch == '\n') ch = 'n';
  }
  return junk;
}

TEST(RobotServer, SurvivesHostileInputAndManyClients) {
  test::FakePickService cell(20);
  RunningServer s(cell, config(64, 5000));
  LineClient robot(s.port());
  ASSERT_TRUE(robot.connected());
  EXPECT_EQ(robot.ask("HELLO"), "OK depal test");
  // The robot holds an outstanding pick while the others misbehave.
  const std::string pick = robot.ask("PICK");
  ASSERT_EQ(pick.substr(0, 7), "PICK 1 ");

  // 1000 malformed or hostile lines from a few connections, each line answered with ERR (or a
  // harmless reply), plus over-long lines that must close only their own connection.
  std::mt19937 rng(11);
  int errs = 0, lines = 0;
  for (int conn = 0; conn < 10; ++conn) {
    LineClient bad(s.port());
    ASSERT_TRUE(bad.connected());
    for (int k = 0; k < 100; ++k, ++lines) {
      const std::string l = hostile_line(rng, lines);
      const std::string reply = bad.ask(l);
      if (reply.rfind("ERR ", 0) == 0) ++errs;
      EXPECT_NE(reply.substr(0, 4), "PICK") << l;  // the outstanding pick blocks new ones
    }
    EXPECT_TRUE(bad.send(std::string(5000, 'A')));
    EXPECT_EQ(bad.line().value_or("").substr(0, 8), "ERR 413 ");
    EXPECT_TRUE(bad.closed_by_server());
  }
  EXPECT_EQ(lines, 1000);
  EXPECT_GT(errs, 900);

  // 50 concurrent clients, all connected at once, interleaving their requests.
  std::vector<LineClient> clients;
  for (int i = 0; i < 50; ++i) {
    clients.emplace_back(s.port());
    ASSERT_TRUE(clients.back().connected());
  }
  for (int round = 0; round < 3; ++round)
    for (auto& c : clients) ASSERT_TRUE(c.send(round == 0 ? "HELLO\n" : "STATUS\n"));
  for (auto& c : clients) {
    EXPECT_EQ(c.line(), "OK depal test");
    for (int round = 1; round < 3; ++round)
      EXPECT_EQ(c.line(), "STATUS picked=0 failed=0 interventions=0");
  }
  // Concurrent clients' threads: each asks for STATUS 20 times while the robot works.
  std::vector<std::thread> threads;
  std::vector<int> good(clients.size(), 0);
  for (size_t i = 0; i < clients.size(); ++i)
    threads.emplace_back([&, i] {
      for (int k = 0; k < 20; ++k)
        good[i] += clients[i].ask("STATUS").rfind("STATUS picked=", 0) == 0;
    });
  // The robot's session is untouched: its pick is still outstanding and it finishes the pallet.
  const auto f = split(pick, ' ');
  EXPECT_EQ(robot.ask("RESULT " + std::string(f[1]) + " OK"), "OK");
  EXPECT_EQ(unload(robot, cell, 50), 19);
  for (auto& t : threads) t.join();
  for (size_t i = 0; i < clients.size(); ++i) EXPECT_EQ(good[i], 20) << "client " << i;
  EXPECT_EQ(robot.ask("STATUS"), "STATUS picked=20 failed=0 interventions=0");
  EXPECT_EQ(cell.violations, 0);
}

TEST(RobotServer, LimitsConnectionsAndIdleTime) {
  test::FakePickService cell(1);
  RunningServer s(cell, config(2, 300));
  LineClient a(s.port()), b(s.port());
  EXPECT_EQ(a.ask("STATUS"), "STATUS picked=0 failed=0 interventions=0");
  EXPECT_EQ(b.ask("STATUS"), "STATUS picked=0 failed=0 interventions=0");
  LineClient third(s.port());
  EXPECT_EQ(third.line().value_or(""), "ERR 503 too many connections (2)");
  EXPECT_TRUE(third.closed_by_server());
  // Partial lines do not count as activity: a is closed after the idle time.
  EXPECT_TRUE(a.send("STA"));
  EXPECT_EQ(a.line().value_or(""), "ERR 408 idle too long; closing");
  EXPECT_TRUE(a.closed_by_server());
  EXPECT_TRUE(b.closed_by_server());
  // The slots are free again.
  LineClient d(s.port());
  EXPECT_EQ(d.ask("STATUS"), "STATUS picked=0 failed=0 interventions=0");
}

TEST(RobotServer, RefusesBadHostsAndBusyPorts) {
  test::FakePickService cell(1);
  PickDesk desk(cell, nullptr, "v");
  ServerConfig c;
  c.host = "localhost:80";
  EXPECT_THROW(RobotServer(desk, c), std::invalid_argument);
  RobotServer first(desk, ServerConfig{});
  c.host = "127.0.0.1";
  c.port = first.port();
  EXPECT_THROW(RobotServer(desk, c), std::runtime_error);
}

}  // namespace
}  // namespace depal::io::robot

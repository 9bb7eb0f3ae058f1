// libFuzzer target: the robot server's line framing, parser and session state machine. The first
// input byte picks the set-up (token or not, chunk size); the rest is the byte stream a client
// sends. Checks that every reply is whole lines of printable ASCII starting with a protocol word,
// that nothing is answered after the session closed, and that the cell's protocol of use holds.

#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "../tests/support/fake_pick_service.hpp"
#include "depal/interfaces/robot_session.hpp"

namespace {

void check_replies(std::string_view out) {
  while (!out.empty()) {
    const size_t nl = out.find('\n');
    if (nl == std::string_view::npos) std::abort();  // a reply without its '\n'
    const std::string_view line = out.substr(0, nl);
    for (const char c : line)
      if (c < 0x20 || c > 0x7e) std::abort();
    bool known = false;
    for (const char* word : {"OK", "PICK ", "EMPTY", "HUMAN ", "STATUS ", "BYE", "ERR "})
      known = known || line.substr(0, std::string_view(word).size()) == word;
    if (!known) std::abort();
    out.remove_prefix(nl + 1);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t setup = data[0];
  const std::string_view stream(reinterpret_cast<const char*>(data + 1), size - 1);
  depal::test::FakePickService cell(3, setup & 1);
  depal::io::robot::PickDesk desk(cell, nullptr, "fuzz");
  depal::io::robot::SessionConfig config;
  if (setup & 2) config.token = "tok";
  depal::io::robot::RobotSession session(desk, config);
  depal::io::robot::RobotSession other(desk, {});
  const size_t chunk = 1 + (setup >> 2);
  for (size_t i = 0; i < stream.size(); i += chunk) {
    const bool was_closed = session.closed();
    const std::string out = session.feed(stream.substr(i, chunk));
    if (was_closed && !out.empty()) std::abort();
    check_replies(out);
  }
  // Whatever the first client did, a second one is served normally.
  check_replies(other.feed("STATUS\n"));
  if (other.closed()) std::abort();
  if (cell.violations != 0) std::abort();
  return 0;
}

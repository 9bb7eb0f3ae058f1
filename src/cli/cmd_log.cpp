// depal log: prints the pick log of depal serve --db.

#include <ctime>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "command.hpp"
#include "depal/interfaces/pick_log.hpp"

namespace depal::cli {

namespace {

std::string utc_time(std::int64_t time_ms) {
  const std::time_t s = static_cast<std::time_t>(time_ms / 1000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  std::ostringstream out;
  out << std::put_time(&tm, "%Y-%m-%dT%H:%M:%S") << '.' << std::setw(3) << std::setfill('0')
      << time_ms % 1000 << 'Z';
  return out.str();
}

nlohmann::json to_json(const io::LogRecord& r) {
  nlohmann::json j = {{"seq", r.seq},
                      {"time_utc", utc_time(r.time_ms)},
                      {"kind", io::to_string(r.kind)},
                      {"session", r.session}};
  j["pick_id"] = r.pick_id ? nlohmann::json(*r.pick_id) : nlohmann::json(nullptr);
  j["pose"] = r.pose ? nlohmann::json(*r.pose) : nlohmann::json(nullptr);
  j["ok"] = r.ok ? nlohmann::json(*r.ok) : nlohmann::json(nullptr);
  j["vacuum_kpa"] = r.vacuum_kpa ? nlohmann::json(*r.vacuum_kpa) : nlohmann::json(nullptr);
  j["code"] = r.code;
  j["text"] = r.text;
  return j;
}

void print_text(const io::LogRecord& r) {
  std::cout << r.seq << ' ' << utc_time(r.time_ms) << ' ' << std::left << std::setw(7)
            << io::to_string(r.kind) << std::right << " session=" << r.session;
  if (r.pick_id) std::cout << " id=" << *r.pick_id;
  if (r.pose) {
    std::cout << " pose=";
    for (size_t i = 0; i < r.pose->size(); ++i)
      std::cout << (i ? " " : "") << std::fixed << std::setprecision(3) << (*r.pose)[i];
    std::cout.unsetf(std::ios::floatfield);
  }
  if (r.ok) std::cout << (*r.ok ? " OK" : " FAIL");
  if (r.vacuum_kpa) std::cout << " vacuum_kpa=" << *r.vacuum_kpa;
  if (r.code) std::cout << " code=" << r.code;
  if (!r.text.empty()) std::cout << " " << r.text;
  std::cout << "\n";
}

struct LogOptions {
  std::string db;
  bool json = false;
};

int run_log(const LogOptions& o) {
  const io::PickLog log(o.db, false);
  const auto records = log.read_all();
  const io::LogResume sum = log.resume();
  if (o.json) {
    nlohmann::json j = {{"db", o.db},
                        {"picked", sum.counters.picked},
                        {"failed", sum.counters.failed},
                        {"interventions", sum.counters.interventions},
                        {"last_pick_id", sum.last_pick_id},
                        {"unreported", sum.unreported},
                        {"records", nlohmann::json::array()}};
    for (const auto& r : records) j["records"].push_back(to_json(r));
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  for (const auto& r : records) print_text(r);
  std::cout << records.size() << " records; picked=" << sum.counters.picked
            << " failed=" << sum.counters.failed << " interventions=" << sum.counters.interventions
            << " last_pick_id=" << sum.last_pick_id << " unreported=" << sum.unreported.size()
            << "\n";
  return kExitOk;
}

const bool registered = register_command(
    "log", "Print the pick log written by depal serve --db",
    [](CLI::App& app) -> std::function<int()> {
      auto o = std::make_shared<LogOptions>();
      app.add_option("--db", o->db, "pick log (SQLite) of depal serve")->required();
      app.add_flag("--json", o->json, "print the records and totals as JSON");
      return [o] { return run_log(*o); };
    });

}  // namespace

}  // namespace depal::cli

#pragma once
// A scripted cell for tests of the robot server (and its fuzz target): it hands out `grasps`
// poses in order, then PalletEmpty; a FAIL result puts the grasp back to be tried again, up to
// `retries` times per grasp, after which it asks for a human. It checks the PickService protocol of
// use (one outstanding grasp, results only for it) and counts violations instead of trusting the
// caller.

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "depal/cell/pick_service.hpp"
#include "depal/geometry/pose.hpp"

namespace depal::test {

class FakePickService : public cell::PickService {
 public:
  /// `n` grasps on a grid above the base, rotated about z by 10 deg steps.
  explicit FakePickService(int n, int retries = 1) : retries_(retries) {
    for (int i = 0; i < n; ++i) {
      Iso3 T = Iso3::Identity();
      T.linear() = rotation_from_kuka({deg2rad(10.0 * i - 90.0), 0.0, kPi});
      T.translation() = Vec3(1000.0 + 100.0 * (i % 5), -300.0 + 150.0 * (i / 5), 400.0 - 5.0 * i);
      todo_.push_back(T);
    }
  }

  cell::NextPick next_pick() override {
    if (outstanding_) ++violations;
    if (todo_.empty()) return cell::PalletEmpty{};
    if (tries_ > retries_) {
      ++counters_.interventions;
      tries_ = 0;
      return cell::HumanIntervention{"box kept failing to lift"};
    }
    cell::Grasp g{next_id_++, todo_.front()};
    outstanding_ = g.id;
    return g;
  }

  void report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) override {
    if (!outstanding_ || *outstanding_ != id) ++violations;
    outstanding_.reset();
    vacuum_seen.push_back(vacuum_kpa);
    if (ok) {
      ++counters_.picked;
      todo_.pop_front();
      tries_ = 0;
    } else {
      ++counters_.failed;
      ++tries_;
    }
  }

  cell::PickCounters status() const override { return counters_; }

  /// The pose the next grasp will have (for checking what went over the wire).
  const Iso3& front() const { return todo_.front(); }
  std::size_t left() const { return todo_.size(); }

  int violations = 0;
  std::vector<std::optional<double>> vacuum_seen;

 private:
  std::deque<Iso3> todo_;
  int retries_;
  int tries_ = 0;
  std::uint64_t next_id_ = 100;
  std::optional<std::uint64_t> outstanding_;
  cell::PickCounters counters_;
};

}  // namespace depal::test

#include "depal/cell/pick_service.hpp"

#include <stdexcept>

namespace depal::cell {

void GraspLedger::require_none_outstanding() const {
  if (outstanding_)
    throw std::logic_error("next_pick() before report_result() of grasp " +
                           std::to_string(*outstanding_));
}

std::uint64_t GraspLedger::issue() {
  require_none_outstanding();
  outstanding_ = next_id_++;
  return *outstanding_;
}

void GraspLedger::close(std::uint64_t id, bool ok) {
  if (!outstanding_ || *outstanding_ != id)
    throw std::logic_error("report_result() for grasp " + std::to_string(id) +
                           " that is not outstanding");
  outstanding_.reset();
  if (ok) {
    ++counters_.picked;
    failures_in_a_row_ = 0;
  } else {
    ++counters_.failed;
    ++failures_in_a_row_;
  }
}

bool GraspLedger::take_failure_limit(int limit) {
  if (failures_in_a_row_ < limit) return false;
  failures_in_a_row_ = 0;
  return true;
}

}  // namespace depal::cell

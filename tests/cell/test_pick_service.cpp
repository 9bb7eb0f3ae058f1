#include <gtest/gtest.h>

#include <stdexcept>

#include "depal/cell/pick_service.hpp"

namespace depal::cell {
namespace {

TEST(GraspLedger, IssuesIncreasingIdsAndCountsTheirResults) {
  GraspLedger ledger;
  EXPECT_FALSE(ledger.outstanding());
  const std::uint64_t a = ledger.issue();
  EXPECT_EQ(ledger.outstanding(), a);
  ledger.close(a, true);
  const std::uint64_t b = ledger.issue();
  EXPECT_GT(b, a);
  ledger.close(b, false);
  ledger.count_intervention();
  EXPECT_FALSE(ledger.outstanding());
  EXPECT_EQ(ledger.counters().picked, 1u);
  EXPECT_EQ(ledger.counters().failed, 1u);
  EXPECT_EQ(ledger.counters().interventions, 1u);
}

TEST(GraspLedger, ProtocolBreachesThrowAndChangeNothing) {
  GraspLedger ledger;
  EXPECT_THROW(ledger.close(1, true), std::logic_error);  // nothing outstanding
  const std::uint64_t id = ledger.issue();
  EXPECT_THROW(ledger.require_none_outstanding(), std::logic_error);
  EXPECT_THROW(ledger.issue(), std::logic_error);
  EXPECT_THROW(ledger.close(id + 1, true), std::logic_error);  // not the outstanding grasp
  EXPECT_EQ(ledger.outstanding(), id);
  EXPECT_EQ(ledger.counters().picked + ledger.counters().failed, 0u);
  ledger.close(id, true);
  EXPECT_NO_THROW(ledger.require_none_outstanding());
  EXPECT_THROW(ledger.close(id, true), std::logic_error);  // reported twice
  EXPECT_EQ(ledger.counters().picked, 1u);
}

TEST(GraspLedger, FailureLimitTripsOncePerLimitFailuresInARowAndASuccessResetsIt) {
  GraspLedger ledger;
  const auto fail = [&] { ledger.close(ledger.issue(), false); };
  fail();
  fail();
  EXPECT_FALSE(ledger.take_failure_limit(3));
  ledger.close(ledger.issue(), true);  // a success: the count starts again
  fail();
  fail();
  EXPECT_FALSE(ledger.take_failure_limit(3));
  fail();
  EXPECT_TRUE(ledger.take_failure_limit(3));
  EXPECT_FALSE(ledger.take_failure_limit(3));  // asked once, then counted afresh
  EXPECT_EQ(ledger.counters().failed, 5u);
}

}  // namespace
}  // namespace depal::cell

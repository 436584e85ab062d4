#include "ingest/kapture/kapture_time_share.h"

#include <gtest/gtest.h>

#include "util/error.h"

namespace dnd {
namespace {

TEST(EveryNthImageTime, ChoosesTheMiddleOfEveryBlockOfDistinctTimes) {
  // Two cameras fire together: the times repeat, unsorted.
  const std::vector<int64_t> times = {50, 0, 10, 20, 30, 40, 0, 10, 20, 30, 40, 50, 60, 70, 80};
  EXPECT_EQ(EveryNthImageTime(times, 4), (std::set<int64_t>{20, 60}));
  EXPECT_EQ(EveryNthImageTime(times, 2), (std::set<int64_t>{10, 30, 50, 70}));
}

TEST(EveryNthImageTime, RefusesEveryTimeAsTest) {
  EXPECT_THROW(EveryNthImageTime({0, 10}, 1), Error);
}

}  // namespace
}  // namespace dnd

#include "ingest/kapture/kapture_ingest_context.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "util/error.h"

namespace dnd::kapture {
namespace {

TEST(RunParallelTest, RunsEveryIndexOnce) {
  for (int threads : {1, 3}) {
    std::vector<std::atomic<int>> calls(97);
    RunParallel(
        calls.size(), threads, [&](size_t i) { ++calls[i]; }, "test");
    for (size_t i = 0; i < calls.size(); ++i) EXPECT_EQ(calls[i].load(), 1) << i;
  }
}

TEST(RunParallelTest, KeepsTheExceptionType) {
  for (int threads : {1, 4}) {
    EXPECT_THROW(RunParallel(
                     50, threads,
                     [](size_t i) {
                       if (i == 7) throw std::out_of_range("frame 7: bad");
                     },
                     "test"),
                 std::out_of_range);
    EXPECT_THROW(RunParallel(
                     50, threads,
                     [](size_t i) {
                       if (i == 3) throw Error("frame 3: bad");
                     },
                     "test"),
                 Error);
  }
}

}  // namespace
}  // namespace dnd::kapture

#include "util/progress.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace dnd {
namespace {

TEST(Progress, CountsFromManyThreadsAndPrintsAFinalLine) {
  ::testing::internal::CaptureStderr();
  {
    Progress progress("unit test", 400);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
      threads.emplace_back([&] {
        for (int i = 0; i < 100; ++i) progress.Advance();
      });
    }
    for (auto& thread : threads) thread.join();
    EXPECT_EQ(progress.done(), 400);
    progress.Finish();
    progress.Finish();  // idempotent
  }
  const std::string output = ::testing::internal::GetCapturedStderr();
  // Not a TTY under CTest: plain lines with the count, the rate and the time.
  EXPECT_NE(output.find("unit test: 400/400"), std::string::npos) << output;
  EXPECT_NE(output.find("done in"), std::string::npos) << output;
  EXPECT_EQ(output.find("unit test: 400/400", output.find("unit test: 400/400") + 1),
            std::string::npos)
      << "final line printed twice: " << output;
}

TEST(Progress, RedrawsFromManyThreadsWithoutARace) {
  // A tiny redraw interval makes every thread read and write the time of the last draw; the
  // TSan build (see README.md) checks that this is race-free.
  ::testing::internal::CaptureStderr();
  {
    Progress progress("redraw", 4000, std::chrono::microseconds(1));
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
      threads.emplace_back([&] {
        for (int i = 0; i < 1000; ++i) progress.Advance();
      });
    }
    for (auto& thread : threads) thread.join();
  }
  const std::string output = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(output.find("ETA"), std::string::npos) << "no intermediate line: " << output;
  EXPECT_NE(output.find("redraw: 4000/4000"), std::string::npos) << output;
}

TEST(Progress, QuietPrintsNothing) {
  Progress::SetQuiet(true);
  ::testing::internal::CaptureStderr();
  {
    Progress progress("quiet", 2);
    progress.Advance(2);
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  Progress::SetQuiet(false);
}

}  // namespace
}  // namespace dnd

#include "util/parallel_for.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "util/error.h"

namespace dnd {
namespace {

// An exception type that is neither dnd::Error nor std::runtime_error, carrying a payload.
struct IndexedFailure : std::exception {
  explicit IndexedFailure(size_t index) : index(index) {}
  const char* what() const noexcept override { return "indexed failure"; }
  size_t index;
};

TEST(ParallelFor, RunsEveryIndexExactlyOnce) {
  for (int threads : {1, 2, 4, 0}) {
    for (size_t count : {size_t{0}, size_t{1}, size_t{7}, size_t{1000}}) {
      std::vector<std::atomic<int>> hits(count);
      ParallelFor(count, threads, [&](size_t i) { hits[i].fetch_add(1); });
      for (size_t i = 0; i < count; ++i) {
        ASSERT_EQ(hits[i].load(), 1) << "index " << i << " of " << count << ", threads " << threads;
      }
    }
  }
}

TEST(ParallelFor, OneThreadRunsInOrderOnTheCallingThread) {
  std::vector<size_t> order;
  const std::thread::id caller = std::this_thread::get_id();
  bool other_thread = false;
  ParallelFor(50, 1, [&](size_t i) {
    order.push_back(i);
    if (std::this_thread::get_id() != caller) other_thread = true;
  });
  ASSERT_EQ(order.size(), 50u);
  for (size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], i);
  EXPECT_FALSE(other_thread);
}

TEST(ParallelFor, RunsBodiesConcurrently) {
  // Indices 0 and 1 each wait for the other: only two threads at once can finish them.
  std::atomic<int> arrived{0};
  std::atomic<bool> timed_out{false};
  ParallelFor(2, 2, [&](size_t) {
    arrived.fetch_add(1);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (arrived.load() < 2) {
      if (std::chrono::steady_clock::now() > deadline) {
        timed_out = true;
        return;
      }
      std::this_thread::yield();
    }
  });
  EXPECT_FALSE(timed_out.load()) << "the two bodies never ran at the same time";
}

TEST(ParallelFor, RethrowsTheOriginalExceptionType) {
  for (int threads : {1, 4}) {
    try {
      ParallelFor(100, threads, [](size_t i) {
        if (i == 37) throw IndexedFailure(i);
      });
      ADD_FAILURE() << "no exception, threads " << threads;
    } catch (const IndexedFailure& failure) {
      EXPECT_EQ(failure.index, 37u);
    }
    EXPECT_THROW(ParallelFor(10, threads,
                             [](size_t i) {
                               if (i == 3) Fail("bad ", i);
                             }),
                 Error);
    EXPECT_THROW(ParallelFor(10, threads,
                             [](size_t i) {
                               if (i == 3) throw std::out_of_range("x");
                             }),
                 std::out_of_range);
    EXPECT_THROW(ParallelFor(10, threads,
                             [](size_t i) {
                               if (i == 3) throw 42;
                             }),
                 int);
  }
}

TEST(ParallelFor, OneThreadStopsAtTheFirstError) {
  std::vector<size_t> ran;
  EXPECT_THROW(ParallelFor(100, 1,
                           [&](size_t i) {
                             ran.push_back(i);
                             if (i == 5) throw IndexedFailure(i);
                           }),
               IndexedFailure);
  EXPECT_EQ(ran, (std::vector<size_t>{0, 1, 2, 3, 4, 5}));
}

TEST(ParallelFor, KeepsTheFirstErrorAndStopsEveryThread) {
  // Every body throws: each thread runs at most one body, and one of their exceptions comes back.
  const int threads = 4;
  std::atomic<int> ran{0};
  try {
    ParallelFor(1000, threads, [&](size_t i) {
      ran.fetch_add(1);
      throw IndexedFailure(i);
    });
    ADD_FAILURE() << "no exception";
  } catch (const IndexedFailure& failure) {
    EXPECT_LT(failure.index, static_cast<size_t>(threads));
  }
  EXPECT_GE(ran.load(), 1);
  EXPECT_LE(ran.load(), threads);
}

TEST(ParallelFor, ErrorStopsSchedulingNewWork) {
  // Index 0 fails at once; the others take a millisecond each (2 s in all on 4 threads).
  std::atomic<int> ran{0};
  EXPECT_THROW(ParallelFor(8000, 4,
                           [&](size_t i) {
                             ran.fetch_add(1);
                             if (i == 0) throw IndexedFailure(i);
                             std::this_thread::sleep_for(std::chrono::milliseconds(1));
                           }),
               IndexedFailure);
  EXPECT_LT(ran.load(), 400) << "work went on after the first error";
}

TEST(ParallelFor, ResolvesThreadCounts) {
  EXPECT_EQ(ResolveThreadCount(3), 3);
  EXPECT_GE(ResolveThreadCount(0), 1);
  EXPECT_GE(ResolveThreadCount(-1), 1);
}

}  // namespace
}  // namespace dnd

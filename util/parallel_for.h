// One thread pool for the whole project: a loop over indices on several threads.
//
// Usage: ParallelFor(frames.size(), options.threads, [&](size_t i) { Process(frames[i]); });
// The first exception a body throws stops the hand-out of new indices and is rethrown on the
// calling thread, with its original type, once every thread has finished its current index.
#pragma once

#include <cstddef>
#include <functional>

namespace dnd {

// Returns `requested` when it is positive, else the number of hardware threads (at least 1).
int ResolveThreadCount(int requested);

// Calls body(i) exactly once for every i in [0, count) on up to ResolveThreadCount(num_threads)
// threads (never more than `count`), the calling thread being one of them; with one thread the
// indices run in order on the calling thread. When a body throws, no new index is started and
// the first exception thrown is rethrown unchanged (std::exception_ptr) after all threads joined.
void ParallelFor(size_t count, int num_threads, const std::function<void(size_t)>& body);

}  // namespace dnd

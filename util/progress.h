// Progress display for long loops: a bar on a TTY, periodic lines otherwise.
//
// Usage: Progress progress("ingest frames", frames.size()); ... progress.Advance(); ...
// progress.Finish(); Thread-safe: Advance() may be called from worker threads.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

namespace dnd {

// Shows the state of a loop of known length on stderr with rate and ETA.
class Progress {
 public:
  // Starts a display labelled `label` for `total` items (0 when unknown) that redraws at most
  // once per `redraw_interval`; zero means ten times a second on a TTY, every five seconds else.
  Progress(std::string label, int64_t total,
           std::chrono::nanoseconds redraw_interval = std::chrono::nanoseconds::zero());
  // Finishes the display if Finish() was not called.
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Marks `count` more items as done and redraws when due.
  void Advance(int64_t count = 1);
  // Prints the final state (items, seconds, rate) once.
  void Finish();
  // Returns the number of items done so far.
  int64_t done() const { return done_.load(); }

  // Disables all progress output in this process (tests, --quiet).
  static void SetQuiet(bool quiet);

 private:
  void Draw(bool final_line);

  std::string label_;
  int64_t total_;
  std::atomic<int64_t> done_{0};
  bool is_tty_;
  std::chrono::steady_clock::duration redraw_interval_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  // Time of the last redraw in steady-clock ticks: read by every Advance() without the lock,
  // written under `mutex_`.
  std::atomic<std::chrono::steady_clock::rep> last_draw_ticks_;
  std::mutex mutex_;
};

}  // namespace dnd

#include "util/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace dnd {

namespace {
std::atomic<bool> g_quiet{false};

std::string FormatSeconds(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const int64_t s = static_cast<int64_t>(seconds + 0.5);
  char buffer[32];
  if (s >= 3600) {
    std::snprintf(buffer, sizeof(buffer), "%lldh%02lldm", static_cast<long long>(s / 3600),
                  static_cast<long long>((s % 3600) / 60));
  } else {
    std::snprintf(buffer, sizeof(buffer), "%lldm%02llds", static_cast<long long>(s / 60),
                  static_cast<long long>(s % 60));
  }
  return buffer;
}
}  // namespace

void Progress::SetQuiet(bool quiet) { g_quiet = quiet; }

Progress::Progress(std::string label, int64_t total, std::chrono::nanoseconds redraw_interval)
    : label_(std::move(label)),
      total_(total),
      is_tty_(::isatty(2) != 0),
      // A bar redraws ten times a second; plain lines appear every five seconds.
      redraw_interval_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          redraw_interval.count() > 0
              ? redraw_interval
              : std::chrono::nanoseconds(is_tty_ ? 100'000'000 : 5'000'000'000))),
      start_(std::chrono::steady_clock::now()),
      last_draw_ticks_(start_.time_since_epoch().count()) {}

Progress::~Progress() { Finish(); }

void Progress::Advance(int64_t count) {
  done_.fetch_add(count);
  const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
  const auto interval = redraw_interval_.count();
  if (now - last_draw_ticks_.load() < interval) return;
  std::lock_guard<std::mutex> lock(mutex_);
  // Another thread may have drawn while this one waited for the lock.
  if (finished_ || now - last_draw_ticks_.load() < interval) return;
  last_draw_ticks_.store(now);
  Draw(false);
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  Draw(true);
}

void Progress::Draw(bool final_line) {
  if (g_quiet) return;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int64_t done = done_.load();
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = (total_ > 0 && rate > 0) ? (total_ - done) / rate : NAN;
  char counts[64];
  if (total_ > 0) {
    std::snprintf(counts, sizeof(counts), "%lld/%lld", static_cast<long long>(done),
                  static_cast<long long>(total_));
  } else {
    std::snprintf(counts, sizeof(counts), "%lld", static_cast<long long>(done));
  }
  if (is_tty_) {
    std::string bar;
    if (total_ > 0) {
      const int width = 30;
      const int filled = static_cast<int>(width * std::min<double>(1.0, double(done) / total_));
      bar = "[" + std::string(filled, '#') + std::string(width - filled, '.') + "] ";
    }
    std::fprintf(stderr, "\r%s %s%s %.1f/s %s %s\033[K", label_.c_str(), bar.c_str(), counts, rate,
                 final_line ? "in" : "ETA", FormatSeconds(final_line ? elapsed : eta).c_str());
    if (final_line) std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "%s: %s %.1f/s %s %s\n", label_.c_str(), counts, rate,
                 final_line ? "done in" : "ETA", FormatSeconds(final_line ? elapsed : eta).c_str());
  }
  std::fflush(stderr);
}

}  // namespace dnd

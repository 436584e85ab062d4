// Running a command as a child process and measuring what it used (wall, CPU, peak RSS).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace dnd {

// What one child process used, from wait4(): its own resources, not the caller's.
struct ChildUsage {
  // Exit code; 128 + signal when a signal ended it.
  int exit_code = 0;
  double wall_s = 0;
  // User and system CPU seconds of the child (all its threads and waited-for descendants).
  double user_s = 0;
  double system_s = 0;
  // Peak resident set size of the child in MiB (ru_maxrss).
  double peak_rss_mib = 0;

  // Returns user_s + system_s.
  double cpu_s() const { return user_s + system_s; }
};

// Runs `argv` (argv[0] a path) with stdout and stderr appended to `log` and stdin from
// /dev/null; the child dies with its parent. Throws dnd::Error when the log cannot be opened
// or fork fails; an exec failure is exit code 127.
ChildUsage RunChildProcess(const std::vector<std::string>& argv, const std::filesystem::path& log);

}  // namespace dnd

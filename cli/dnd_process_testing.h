// Test helpers that run the built `dnd` binary as a child process with an argument vector (no
// shell): to completion (RunDnd), or in the background to be killed (StartDnd).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "util/file_util.h"

namespace dnd::testing_dnd {

// What a finished `dnd` run printed and returned.
struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Returns build/bin/dnd.
inline std::string DndBinary() { return std::string(DND_BINARY_DIR) + "/bin/dnd"; }

// Replaces the calling (child) process by `dnd args` (never returns).
[[noreturn]] inline void ExecDnd(const std::vector<std::string>& args) {
  const std::string binary = DndBinary();
  std::vector<char*> argv = {const_cast<char*>(binary.c_str())};
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(binary.c_str(), argv.data());
  ::_exit(127);
}

// Runs `dnd args` in `cwd`; `file_size_limit` > 0 runs it with RLIMIT_FSIZE and SIGXFSZ ignored,
// so that writes past the limit fail with EFBIG (stdout then goes to /dev/null; stderr always
// comes through a pipe, which the limit does not cover).
inline RunResult RunDnd(const std::vector<std::string>& args, const std::filesystem::path& cwd,
                        rlim_t file_size_limit = 0) {
  const std::filesystem::path out_path = cwd / ".dnd_stdout";
  int err_pipe[2];
  if (::pipe(err_pipe) != 0) return {};
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(err_pipe[0]);
    if (::chdir(cwd.c_str()) != 0) ::_exit(126);
    const int out = file_size_limit > 0
                        ? ::open("/dev/null", O_WRONLY)
                        : ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out < 0 || ::dup2(out, 1) < 0 || ::dup2(err_pipe[1], 2) < 0) ::_exit(126);
    if (file_size_limit > 0) {
      ::signal(SIGXFSZ, SIG_IGN);
      const struct rlimit limit = {file_size_limit, file_size_limit};
      if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(126);
    }
    ExecDnd(args);
  }
  ::close(err_pipe[1]);
  RunResult result;
  char buffer[4096];
  for (ssize_t n; (n = ::read(err_pipe[0], buffer, sizeof(buffer))) > 0;) {
    result.err.append(buffer, static_cast<size_t>(n));
  }
  ::close(err_pipe[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (std::filesystem::exists(out_path)) {
    result.out = ReadFileToString(out_path);
    std::filesystem::remove(out_path);
  }
  return result;
}

// Starts `dnd args` in `cwd` in the background with stdout and stderr appended to `log`;
// returns its pid (wait for it with waitpid).
inline pid_t StartDnd(const std::vector<std::string>& args, const std::filesystem::path& cwd,
                      const std::filesystem::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(cwd.c_str()) != 0) ::_exit(126);
    const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (out < 0 || ::dup2(out, 1) < 0 || ::dup2(out, 2) < 0) ::_exit(126);
    ExecDnd(args);
  }
  return pid;
}

// Runs `dnd` with `words` split at single spaces (no shell, so no quoting: for arguments without
// spaces) in the test's temporary folder ($TMPDIR, one per test executable); the result's `out`
// holds what it printed on stdout followed by what it printed on stderr.
inline RunResult RunDndWords(const std::string& words) {
  std::vector<std::string> args;
  for (size_t start = 0; start <= words.size();) {
    const size_t end = std::min(words.find(' ', start), words.size());
    if (end > start) args.push_back(words.substr(start, end - start));
    start = end + 1;
  }
  RunResult result = RunDnd(args, std::filesystem::temp_directory_path());
  result.out += result.err;
  result.err.clear();
  return result;
}

}  // namespace dnd::testing_dnd

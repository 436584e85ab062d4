#include "util/unit_lock.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <functional>
#include <optional>
#include <regex>
#include <system_error>
#include <vector>

#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

std::string HostName() {
  char name[256] = {0};
  if (gethostname(name, sizeof(name) - 1) != 0) return "unknown-host";
  return name;
}

bool ProcessAlive(int64_t pid) {
  if (pid <= 0 || pid > INT32_MAX) return false;
  return kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

namespace {

// Reads what the open lock file holds (at most a line).
std::string ReadLockText(int fd) {
  char buffer[512];
  const ssize_t n = pread(fd, buffer, sizeof(buffer), 0);
  return n > 0 ? std::string(buffer, static_cast<size_t>(n)) : std::string();
}

// The holder that a lock file names.
struct Holder {
  int64_t pid = -1;
  std::string host;
};

Holder ParseHolder(const std::string& text) {
  Holder holder;
  const std::vector<std::string> parts = SplitAndTrim(text, ' ');
  if (!parts.empty()) holder.pid = ParseInt64(parts[0]).value_or(-1);
  if (parts.size() >= 2) holder.host = parts[1];
  return holder;
}

[[noreturn]] void RefuseHeld(const fs::path& path, const std::string& unit, const Holder& h) {
  Fail(path.string(), ": ", unit, " is held by pid ", h.pid > 0 ? std::to_string(h.pid) : "?",
       " on host ", h.host.empty() ? "?" : h.host,
       " (remove the lock file if that process is gone)");
}

// True when `fd` is still the file at `path` (a holder that released the lock unlinks it first).
bool SameFile(int fd, const fs::path& path) {
  struct stat open_file {};
  struct stat named {};
  if (fstat(fd, &open_file) != 0 || stat(path.c_str(), &named) != 0) return false;
  return open_file.st_dev == named.st_dev && open_file.st_ino == named.st_ino;
}

}  // namespace

UnitLock::UnitLock(fs::path lock_path, std::string unit)
    : path_(std::move(lock_path)), unit_(std::move(unit)) {
  for (int attempt = 0; attempt < 8; ++attempt) {
    const int fd = open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) Fail(path_.string(), ": cannot open the lock file: ", std::strerror(errno));
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      const std::string text = ReadLockText(fd);
      close(fd);
      if (error == EWOULDBLOCK) RefuseHeld(path_, unit_, ParseHolder(text));
      Fail(path_.string(), ": cannot lock: ", std::strerror(error));
    }
    if (!SameFile(fd, path_)) {  // released and removed in between: try the new file
      close(fd);
      continue;
    }
    // Ours until we close it. What the file names decides whether it was free or stale.
    const std::string text = ReadLockText(fd);
    if (!text.empty()) {
      const Holder holder = ParseHolder(text);
      if (holder.pid <= 0 || holder.host != HostName() || ProcessAlive(holder.pid)) {
        close(fd);
        RefuseHeld(path_, unit_, holder);
      }
      took_over_stale_ = true;
    }
    const std::string mine = std::to_string(getpid()) + " " + HostName() + "\n";
    const bool written = ftruncate(fd, 0) == 0 && pwrite(fd, mine.data(), mine.size(), 0) ==
                                                      static_cast<ssize_t>(mine.size());
    if (!written) {
      unlink(path_.c_str());
      close(fd);
      Fail(path_.string(), ": cannot write the lock file: ", std::strerror(errno));
    }
    fd_ = fd;
    return;
  }
  Fail(path_.string(), ": could not take the lock for ", unit_);
}

UnitLock::~UnitLock() {
  if (fd_ < 0) return;
  // Unlinked while still flocked: a process waiting on the old file sees it is gone.
  unlink(path_.c_str());
  close(fd_);
}

namespace {

// Removes the entries directly inside `dir` whose file name `remove` accepts (collected first,
// then removed); returns how many were removed (0 when `dir` does not exist).
int RemoveEntriesIf(const fs::path& dir, const std::function<bool(const std::string&)>& remove) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  std::vector<fs::path> found;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (remove(e.path().filename().string())) found.push_back(e.path());
  }
  int removed = 0;
  for (const fs::path& p : found) {
    std::error_code ignored;
    if (fs::remove_all(p, ignored) > 0) ++removed;
  }
  return removed;
}

}  // namespace

int RemoveStaleTemporaries(const fs::path& path) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const std::string prefix = path.stem().string() + ".tmp-";
  const std::string extension = path.extension().string();
  const std::regex pattern("([0-9]+)-[0-9]+-[0-9]+");
  return RemoveEntriesIf(dir, [&](const std::string& name) {
    if (name.size() <= prefix.size() + extension.size() || name.rfind(prefix, 0) != 0 ||
        name.compare(name.size() - extension.size(), extension.size(), extension) != 0) {
      return false;
    }
    const std::string middle =
        name.substr(prefix.size(), name.size() - prefix.size() - extension.size());
    std::smatch match;
    if (!std::regex_match(middle, match, pattern)) return false;
    const std::optional<int64_t> pid = ParseInt64(match[1].str());
    return pid && !ProcessAlive(*pid);
  });
}

int RemoveOwnedTemporaries(const fs::path& dir,
                           const std::function<bool(const std::string& target)>& owned) {
  return RemoveEntriesIf(dir, [&](const std::string& name) {
    const std::optional<std::string> target = TemporaryTarget(name);
    return target && owned(*target);
  });
}

}  // namespace dnd

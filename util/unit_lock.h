// Locks on units of work: a cell of an experiment, a stage or shard of an ingest, a pack, a
// rank of a training. Several units may write into one output folder at once (the shards of an
// ingest, the ranks of a training); the same unit started twice must refuse.
//
// The lock is a file holding "pid host\n" of its holder, who keeps it flock()ed while the unit
// runs and removes it at the end. A process that finds the file:
//   - refuses when another process holds the flock, or when the file names a live pid on this
//     host (a holder that did not flock it);
//   - takes it over when it names a pid of this host that no longer exists (a killed run);
//   - refuses when it names another host: that pid cannot be checked from here, so the error
//     says to remove the lock file once that process is gone.
// Refusals are one line: `<lock file>: <unit> is held by pid P on host H (...)`.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace dnd {

// An exclusive lock on one unit of work (see above); released by the destructor.
class UnitLock {
 public:
  // Takes the lock at `lock_path` for `unit` (words for the error, e.g. "the cell"); throws
  // dnd::Error naming the lock file and the holder's pid and host when it is held.
  UnitLock(std::filesystem::path lock_path, std::string unit);
  // Removes the lock file and drops the flock.
  ~UnitLock();
  UnitLock(const UnitLock&) = delete;
  UnitLock& operator=(const UnitLock&) = delete;

  // Returns true when the lock was taken over from a holder that no longer exists.
  bool took_over_stale() const { return took_over_stale_; }

  // Returns the lock file's path.
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::string unit_;
  int fd_ = -1;
  bool took_over_stale_ = false;
};

// Returns this machine's host name ("unknown-host" when it cannot be read).
std::string HostName();

// True when process `pid` exists on this host.
bool ProcessAlive(int64_t pid);

// Removes the temporaries that TemporarySiblingPath(`path`) names ("<stem>.tmp-PID-T-N<ext>"
// beside `path`) whose process PID no longer exists on this host; returns how many were
// removed. Call it only while holding the unit's lock for `path` (a temporary of another host
// cannot be told from a dead one).
int RemoveStaleTemporaries(const std::filesystem::path& path);

// Removes the temporaries directly inside folder `dir` ("<stem>.tmp-PID-T-N<ext>", whatever
// the PID) whose target name "<stem><ext>" `owned` accepts; returns how many were removed (0
// when `dir` does not exist). For the files of a unit whose lock the caller holds: no other
// process writes them, so a temporary of one is a killed run's, on any host.
int RemoveOwnedTemporaries(const std::filesystem::path& dir,
                           const std::function<bool(const std::string& target)>& owned);

}  // namespace dnd

#include "util/unit_lock.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

fs::path TestDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("unit_lock_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// The error of taking `lock_path`, or "" when it was taken.
std::string Refusal(const fs::path& lock_path) {
  try {
    UnitLock lock(lock_path, "the unit");
    return "";
  } catch (const Error& error) {
    return error.what();
  }
}

TEST(UnitLock, RefusesASecondLockInTheSameProcessAndRemovesItsFile) {
  const fs::path lock_path = TestDir("same") / "a.lock";
  {
    UnitLock lock(lock_path, "the unit");
    EXPECT_FALSE(lock.took_over_stale());
    EXPECT_EQ(ReadFileToString(lock_path), std::to_string(getpid()) + " " + HostName() + "\n");
    const std::string message = Refusal(lock_path);
    EXPECT_NE(message.find(lock_path.string() + ": the unit is held by pid " +
                           std::to_string(getpid()) + " on host " + HostName()),
              std::string::npos)
        << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(lock_path));
  EXPECT_EQ(Refusal(lock_path), "");
}

TEST(UnitLock, RefusesALiveChildHolderAndTakesOverOnceItIsKilled) {
  const fs::path lock_path = TestDir("child") / "a.lock";
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(ready[0]);
    try {
      UnitLock lock(lock_path, "the unit");
      const char byte = 1;
      if (write(ready[1], &byte, 1) != 1) _exit(2);
      pause();  // holds the lock until killed
    } catch (...) {
      _exit(3);
    }
    _exit(0);
  }
  close(ready[1]);
  char byte = 0;
  ASSERT_EQ(read(ready[0], &byte, 1), 1) << "the child did not take the lock";
  close(ready[0]);
  const std::string message = Refusal(lock_path);
  EXPECT_NE(message.find("held by pid " + std::to_string(child) + " on host " + HostName()),
            std::string::npos)
      << message;
  // SIGKILL: the lock file stays, naming a pid that is gone; the next process takes it over.
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(fs::exists(lock_path));
  {
    UnitLock lock(lock_path, "the unit");
    EXPECT_TRUE(lock.took_over_stale());
    EXPECT_EQ(ReadFileToString(lock_path), std::to_string(getpid()) + " " + HostName() + "\n");
  }
  EXPECT_FALSE(fs::exists(lock_path));
}

TEST(UnitLock, ReadsHoldersThatDidNotFlockAndRefusesOtherHosts) {
  const fs::path lock_path = TestDir("files") / "a.lock";
  // A live pid of this host (this process) named by a plain file: refused.
  WriteFileAtomic(lock_path, std::to_string(getpid()) + " " + HostName() + "\n");
  EXPECT_NE(Refusal(lock_path).find("pid " + std::to_string(getpid())), std::string::npos);
  EXPECT_TRUE(fs::exists(lock_path));
  // A holder that exited: stale, taken over.
  const pid_t child = fork();
  if (child == 0) _exit(0);
  int status = 0;
  waitpid(child, &status, 0);
  WriteFileAtomic(lock_path, std::to_string(child) + " " + HostName() + "\n");
  {
    UnitLock lock(lock_path, "the unit");
    EXPECT_TRUE(lock.took_over_stale());
  }
  // Another host's pid cannot be checked from here: refused, even when no such pid lives here.
  WriteFileAtomic(lock_path, std::to_string(child) + " some-other-host\n");
  const std::string message = Refusal(lock_path);
  EXPECT_NE(message.find("pid " + std::to_string(child) + " on host some-other-host"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("remove the lock file if that process is gone"), std::string::npos);
  // Unreadable contents name no holder: refused, not taken over.
  WriteFileAtomic(lock_path, "garbage\n");
  EXPECT_NE(Refusal(lock_path).find("held by pid ? on host ?"), std::string::npos);
}

TEST(UnitLock, RemovesTheTemporariesOfDeadProcessesOnly) {
  const fs::path dir = TestDir("temporaries");
  const pid_t child = fork();
  if (child == 0) _exit(0);
  int status = 0;
  waitpid(child, &status, 0);
  const std::string dead = std::to_string(child), alive = std::to_string(getpid());
  fs::create_directories(dir / ("pack.tmp-" + dead + "-12-0.v1"));
  WriteFileAtomic(dir / ("pack.tmp-" + dead + "-12-0.v1") / "x", "x");
  fs::create_directories(dir / ("pack.tmp-" + alive + "-12-1.v1"));  // a live writer's
  fs::create_directories(dir / ("pack.tmp-" + dead + "-12-2.v2"));   // another output's
  fs::create_directories(dir / "pack.v1");
  EXPECT_EQ(RemoveStaleTemporaries(dir / "pack.v1"), 1);
  EXPECT_FALSE(fs::exists(dir / ("pack.tmp-" + dead + "-12-0.v1")));
  EXPECT_TRUE(fs::exists(dir / ("pack.tmp-" + alive + "-12-1.v1")));
  EXPECT_TRUE(fs::exists(dir / ("pack.tmp-" + dead + "-12-2.v2")));
  EXPECT_TRUE(fs::exists(dir / "pack.v1"));
  // The names TemporarySiblingPath gives match.
  const fs::path temporary = TemporarySiblingPath(dir / "out");
  EXPECT_EQ(temporary.filename().string().rfind("out.tmp-" + alive + "-", 0), 0u);
  EXPECT_TRUE(IsTemporaryName(temporary.filename().string()));
  EXPECT_TRUE(IsTemporaryName(TemporarySiblingPath(dir / "a.json").filename().string()));
  EXPECT_TRUE(IsTemporaryName("pack.tmp-12-3-4.v1"));
  for (const char* name : {"out", "a.tmp", "a.tmp-12", "a.tmp-x-1-2", "tmp-1-2-3", "a.json"}) {
    EXPECT_FALSE(IsTemporaryName(name)) << name;
  }
}

TEST(UnitLock, RemovesTheOwnedTemporariesWhateverTheirProcess) {
  const fs::path dir = TestDir("owned_temporaries");
  const std::string alive = std::to_string(getpid());
  WriteFileAtomic(dir / ("f1.tmp-" + alive + "-3-0.png"), "x");  // even a live pid's
  WriteFileAtomic(dir / "f1.tmp-999999-3-1.png", "x");
  WriteFileAtomic(dir / "a.b.tmp-999999-3-2.json", "x");  // a dotted stem
  WriteFileAtomic(dir / "f2.tmp-999999-3-3.png", "x");    // not owned
  WriteFileAtomic(dir / "f1.png", "x");                   // the output itself
  const std::function<bool(const std::string&)> owned = [](const std::string& target) {
    return target == "f1.png" || target == "a.b.json";
  };
  EXPECT_EQ(RemoveOwnedTemporaries(dir, owned), 3);
  EXPECT_TRUE(fs::exists(dir / "f2.tmp-999999-3-3.png"));
  EXPECT_TRUE(fs::exists(dir / "f1.png"));
  EXPECT_EQ(RemoveOwnedTemporaries(dir, owned), 0);
  EXPECT_EQ(RemoveOwnedTemporaries(dir / "missing", owned), 0);
  EXPECT_EQ(TemporaryTarget("a.b.tmp-1-2-3.json").value_or(""), "a.b.json");
  EXPECT_EQ(TemporaryTarget("out.tmp-1-2-3").value_or(""), "out");
  EXPECT_FALSE(TemporaryTarget("out.json").has_value());
}

}  // namespace
}  // namespace dnd

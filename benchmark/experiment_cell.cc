#include "benchmark/experiment_cell.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <random>

#include "util/error.h"
#include "util/file_util.h"
#include "util/sha256.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

std::string ConfigHash(const json& config) { return Sha256Hex(config.dump()); }

void WriteCellRecord(const fs::path& dir, const CellRecord& record) {
  json j;
  j["schema"] = "dnd.experiment_cell";
  j["schema_version"] = 1;
  j["cell"] = record.cell;
  j["config_hash"] = record.config_hash;
  j["config"] = record.config;
  j["commands"] = record.commands;
  j["output_id"] = record.output_id;
  j["wall_s"] = record.wall_s;
  j["created_utc"] = record.created_utc;
  j["git_hash"] = record.git_hash;
  j["version"] = record.version;
  WriteFileAtomic(dir / "cell.json", j.dump(2) + "\n");
}

std::optional<CellRecord> ReadCellRecord(const fs::path& dir) {
  const fs::path path = dir / "cell.json";
  if (!fs::is_regular_file(path)) return std::nullopt;
  try {
    const json j = json::parse(ReadFileToString(path));
    if (j.value("schema", "") != "dnd.experiment_cell") return std::nullopt;
    CellRecord record;
    record.cell = j.at("cell").get<std::string>();
    record.config_hash = j.at("config_hash").get<std::string>();
    record.config = j.at("config");
    record.commands = j.at("commands").get<std::vector<std::vector<std::string>>>();
    record.output_id = j.at("output_id").get<std::string>();
    record.wall_s = j.value("wall_s", 0.0);
    record.created_utc = j.value("created_utc", "");
    record.git_hash = j.value("git_hash", "");
    record.version = j.value("version", "");
    return record;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::string NewOutputId() {
  std::random_device device;
  std::string id;
  static const char* hex = "0123456789abcdef";
  for (int i = 0; i < 32; ++i) id.push_back(hex[device() % 16]);
  return id;
}

std::string HostName() {
  char name[256] = {0};
  if (gethostname(name, sizeof(name) - 1) != 0) return "unknown-host";
  return name;
}

namespace {

// Creates the lock file exclusively; returns false when it exists.
bool CreateLockFile(const fs::path& path) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (errno == EEXIST) return false;
    Fail(path.string(), ": cannot create the cell lock: ", std::strerror(errno));
  }
  const std::string text = std::to_string(getpid()) + " " + HostName() + "\n";
  const bool written = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  close(fd);
  if (!written) {
    unlink(path.c_str());
    Fail(path.string(), ": cannot write the cell lock");
  }
  return true;
}

// True when process `pid` exists on this host.
bool ProcessAlive(int64_t pid) {
  if (pid <= 0) return false;
  return kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

}  // namespace

CellLock::CellLock(fs::path lock_path) : path_(std::move(lock_path)) {
  for (int attempt = 0; attempt < 2; ++attempt) {
    if (CreateLockFile(path_)) return;
    std::string text;
    try {
      text = ReadFileToString(path_);
    } catch (const Error&) {
      continue;  // removed in between: try again
    }
    const std::vector<std::string> parts = SplitAndTrim(text, ' ');
    const std::optional<int64_t> parsed = parts.empty() ? std::nullopt : ParseInt64(parts[0]);
    const int64_t pid = parsed.value_or(-1);
    const std::string host = parts.size() >= 2 ? parts[1] : "";
    if (pid > 0 && host == HostName() && !ProcessAlive(pid)) {
      // A dead holder on this host: take the lock over.
      std::error_code ignored;
      fs::remove(path_, ignored);
      took_over_stale_ = true;
      continue;
    }
    Fail(path_.string(), ": the cell is being computed by pid ",
         pid > 0 ? std::to_string(pid) : "?", " on host ", host.empty() ? "?" : host,
         " (remove the lock file if that process is gone)");
  }
  Fail(path_.string(), ": could not take the cell lock");
}

CellLock::~CellLock() {
  std::error_code ignored;
  fs::remove(path_, ignored);
}

}  // namespace dnd

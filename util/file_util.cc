#include "util/file_util.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <system_error>
#include <thread>

#include "util/error.h"

namespace dnd {

namespace fs = std::filesystem;

std::string ReadFileToString(const fs::path& path) {
  std::ifstream stream(path, std::ios::binary);
  if (!stream) Fail(path.string(), ": cannot open file for reading");
  std::ostringstream buffer;
  buffer << stream.rdbuf();
  if (stream.bad()) Fail(path.string(), ": read error");
  return buffer.str();
}

std::vector<std::string> ReadLines(const fs::path& path) {
  const std::string text = ReadFileToString(path);
  std::vector<std::string> lines;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    start = end + 1;
  }
  return lines;
}

fs::path TemporarySiblingPath(const fs::path& path) {
  static std::atomic<uint64_t> counter{0};
  const uint64_t id = counter.fetch_add(1);
  const size_t thread_hash = std::hash<std::thread::id>()(std::this_thread::get_id()) % 100000;
  fs::path tmp = path;
  tmp.replace_filename(path.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                       std::to_string(thread_hash) + "-" + std::to_string(id) +
                       path.extension().string());
  return tmp;
}

bool IsTemporaryName(const std::string& file_name) {
  return TemporaryTarget(file_name).has_value();
}

std::optional<std::string> TemporaryTarget(const std::string& file_name) {
  static const std::regex pattern("(.*)\\.tmp-[0-9]+-[0-9]+-[0-9]+((\\.[^.]*)?)");
  std::smatch match;
  if (!std::regex_match(file_name, match, pattern)) return std::nullopt;
  return match[1].str() + match[2].str();
}

void WriteFileAtomic(const fs::path& path, const std::string& bytes) {
  WriteViaTemporary(path, [&](const fs::path& tmp) {
    std::FILE* file = std::fopen(tmp.c_str(), "wb");
    if (file == nullptr) Fail(path.string(), ": cannot open for writing");
    const size_t written = std::fwrite(bytes.data(), 1, bytes.size(), file);
    const bool flushed = std::fflush(file) == 0;
    std::fclose(file);
    if (written != bytes.size() || !flushed) Fail(path.string(), ": write failed (disk full?)");
  });
}

void WriteViaTemporary(const fs::path& path, const std::function<void(const fs::path&)>& writer) {
  if (path.has_parent_path()) CreateDirectories(path.parent_path());
  const fs::path tmp = TemporarySiblingPath(path);
  try {
    writer(tmp);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    Fail(path.string(), ": cannot rename temporary file into place");
  }
}

void CreateDirectories(const fs::path& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec && !fs::is_directory(dir)) Fail(dir.string(), ": cannot create directory: ", ec.message());
}

int64_t FileSizeOrMinusOne(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return -1;
  const auto size = fs::file_size(path, ec);
  return ec ? -1 : static_cast<int64_t>(size);
}

bool IsFileNameSafe(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace dnd

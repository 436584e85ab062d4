#include "util/provenance.h"

#include <ctime>
#include <mutex>

#include "util/file_util.h"
#include "util/json_fields.h"
#include "util/sha256.h"
#include "util/version.h"

namespace dnd {

namespace {
std::mutex g_mutex;
std::string g_command_line;

std::string QuoteArgument(const std::string& arg) {
  if (!arg.empty() && arg.find_first_of(" \t\"'\\$") == std::string::npos) return arg;
  std::string out = "'";
  for (char c : arg) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}
}  // namespace

void SetProcessCommandLine(int argc, const char* const* argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    if (i > 0) line += ' ';
    line += QuoteArgument(argv[i]);
  }
  std::lock_guard<std::mutex> lock(g_mutex);
  g_command_line = line;
}

std::string ProcessCommandLine() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_command_line;
}

Provenance Provenance::ForCurrentProcess() {
  Provenance provenance;
  provenance.command_line = ProcessCommandLine();
  return provenance;
}

void Provenance::AddInputFile(const std::string& name, const std::filesystem::path& path) {
  inputs[name] = {path.string(), Sha256File(path)};
}

void Provenance::AddInputHash(const std::string& name, const std::string& path,
                              const std::string& sha256) {
  inputs[name] = {path, sha256};
}

std::string Provenance::ToJson() const {
  nlohmann::ordered_json json;
  json["tool"] = "dnd";
  json["version"] = DndVersion();
  json["git_hash"] = DndGitHash();
  json["command_line"] = command_line;
  json["created_utc"] = UtcNow();
  json["options"] = nlohmann::ordered_json::object();
  for (const auto& [key, value] : options) json["options"][key] = value;
  json["inputs"] = nlohmann::ordered_json::object();
  for (const auto& [name, input] : inputs) {
    json["inputs"][name] = {{"path", input.first}, {"sha256", input.second}};
  }
  json["versions"] = nlohmann::ordered_json::object();
  for (const auto& [key, value] : versions) json["versions"][key] = value;
  json["commands"] = commands;
  json["notes"] = notes;
  return DumpJsonLine(json);
}

void Provenance::WriteToDirectory(const std::filesystem::path& dir) const {
  WriteFileAtomic(dir / kProvenanceFileName, ToJson());
}

}  // namespace dnd

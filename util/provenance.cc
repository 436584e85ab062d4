#include "util/provenance.h"

#include <ctime>
#include <mutex>

#include "util/file_util.h"
#include "util/json_writer.h"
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
  JsonWriter json;
  json.BeginObject();
  json.Key("tool");
  json.String("dnd");
  json.Key("version");
  json.String(DndVersion());
  json.Key("git_hash");
  json.String(DndGitHash());
  json.Key("command_line");
  json.String(command_line);
  json.Key("created_utc");
  json.String(UtcNow());
  json.Key("options");
  json.BeginObject();
  for (const auto& [key, value] : options) {
    json.Key(key);
    json.String(value);
  }
  json.EndObject();
  json.Key("inputs");
  json.BeginObject();
  for (const auto& [name, input] : inputs) {
    json.Key(name);
    json.BeginObject();
    json.Key("path");
    json.String(input.first);
    json.Key("sha256");
    json.String(input.second);
    json.EndObject();
  }
  json.EndObject();
  json.Key("versions");
  json.BeginObject();
  for (const auto& [key, value] : versions) {
    json.Key(key);
    json.String(value);
  }
  json.EndObject();
  json.Key("commands");
  json.BeginArray();
  for (const auto& command : commands) json.String(command);
  json.EndArray();
  json.Key("notes");
  json.BeginArray();
  for (const auto& note : notes) json.String(note);
  json.EndArray();
  json.EndObject();
  return json.str() + "\n";
}

void Provenance::WriteToDirectory(const std::filesystem::path& dir) const {
  WriteFileAtomic(dir / kProvenanceFileName, ToJson());
}

}  // namespace dnd

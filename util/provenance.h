// The provenance record written into every output folder.
//
// File `provenance.json` (kept out of byte-for-byte comparisons of data files):
//   tool            "dnd"
//   version         suite version (DndVersion())
//   git_hash        commit of the source tree (DndGitHash())
//   command_line    the full command line, arguments joined by spaces (quoted when needed)
//   created_utc     ISO-8601 time the record was written
//   options         {name: value} as strings, every option the command ran with
//   inputs          {name: {"path": ..., "sha256": ...}} hashes of the inputs that made it
//   versions        {library or tool: version} (e.g. "colmap": "3.8")
//   commands        [external command lines run, in order] (e.g. COLMAP steps)
//   notes           [free-form remarks: skipped stages, deviations]
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace dnd {

// What made an output folder: command, options, versions and input hashes.
struct Provenance {
  std::string command_line;
  std::map<std::string, std::string> options;
  std::map<std::string, std::pair<std::string, std::string>> inputs;  // name -> (path, sha256)
  std::map<std::string, std::string> versions;
  std::vector<std::string> commands;
  std::vector<std::string> notes;

  // Returns a record pre-filled with the process's command line (see SetProcessCommandLine).
  static Provenance ForCurrentProcess();

  // Hashes `path` (a file) and records it as input `name`.
  void AddInputFile(const std::string& name, const std::filesystem::path& path);

  // Records input `name` with an already-known hash (e.g. of a whole split).
  void AddInputHash(const std::string& name, const std::string& path, const std::string& sha256);

  // Returns the record as JSON text.
  std::string ToJson() const;

  // Writes `dir/provenance.json` atomically.
  void WriteToDirectory(const std::filesystem::path& dir) const;
};

// Stores the process's arguments so that every provenance record carries them.
void SetProcessCommandLine(int argc, const char* const* argv);

// Returns the stored command line (empty when SetProcessCommandLine was not called).
std::string ProcessCommandLine();

// File name of the provenance record inside an output folder.
inline constexpr const char* kProvenanceFileName = "provenance.json";

}  // namespace dnd

// File helpers: whole-file reads, atomic writes (temporary name, then rename), paths.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace dnd {

// Reads a whole file into a string; throws dnd::Error naming the file if it cannot be read.
std::string ReadFileToString(const std::filesystem::path& path);

// Reads a file as lines (without line terminators; a missing final newline is fine).
std::vector<std::string> ReadLines(const std::filesystem::path& path);

// Returns a temporary sibling name for `path` that is unique to this process and thread.
std::filesystem::path TemporarySiblingPath(const std::filesystem::path& path);

// True when `file_name` has the form TemporarySiblingPath gives: "<stem>.tmp-PID-T-N<ext>",
// the temporary of a write that may not have finished.
bool IsTemporaryName(const std::string& file_name);

// Returns the name that the temporary `file_name` was to be renamed to ("a.png" for
// "a.tmp-12-3-4.png"), or nullopt when `file_name` is not a temporary's name.
std::optional<std::string> TemporaryTarget(const std::string& file_name);

// Writes `bytes` to `path` atomically: a temporary sibling is written, flushed and renamed.
// An interrupted run leaves at most a "*.tmp-*" file, never a truncated `path`.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& bytes);

// Calls `writer(temporary_path)` and renames the result to `path`; removes the temporary on
// failure. For libraries (OpenCV, OpenImageIO) that write files themselves. The temporary keeps
// `path`'s extension so that format selection by extension still works.
void WriteViaTemporary(const std::filesystem::path& path,
                       const std::function<void(const std::filesystem::path&)>& writer);

// Creates `dir` and its parents if needed; throws dnd::Error naming it on failure.
void CreateDirectories(const std::filesystem::path& dir);

// Returns the size of a regular file in bytes, or -1 if it does not exist.
int64_t FileSizeOrMinusOne(const std::filesystem::path& path);

// Returns true when `name` is a safe file name stem: [A-Za-z0-9._-]+, not "." or "..".
bool IsFileNameSafe(const std::string& name);

}  // namespace dnd

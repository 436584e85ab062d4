// Fuzz targets of the file readers: one function per reader that takes raw bytes, writes them
// where the reader expects a file, and calls the reader. Bad input may only end in dnd::Error;
// any other exception, crash, hang or sanitizer report is a finding.
//
// The same functions run under libFuzzer (fuzz_main.cc, `make fuzz`) and in the normal test
// suite (fuzz_regressions_test.cc replays tests/fuzz/regressions/<target>/*).
//
// Inputs of readers that need several files are sections separated by kFuzzSectionSeparator,
// in the order the target's description names them; an empty or missing section means the file
// is absent.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace dnd::fuzz {

// The separator between the files of one multi-file input.
inline constexpr char kFuzzSectionSeparator[] = "\n@@dnd-fuzz-file@@\n";

// A fuzz target: returns 0 (libFuzzer's convention); throws only what is a finding.
using FuzzFunction = int (*)(const uint8_t* data, size_t size);

// One registered target.
struct FuzzTarget {
  const char* name;
  FuzzFunction run;
  // The reader and, for multi-file inputs, the order of the sections.
  const char* what;
};

// Returns every target, in a fixed order.
const std::vector<FuzzTarget>& FuzzTargets();

// Returns the target named `name`, or nullptr.
const FuzzTarget* FindFuzzTarget(const std::string& name);

// Splits `data` at kFuzzSectionSeparator into exactly `count` sections (missing ones empty;
// the last one keeps any further separators).
std::vector<std::string> SplitFuzzSections(const uint8_t* data, size_t size, size_t count);

// Joins files into one multi-file input (the inverse of SplitFuzzSections).
std::string JoinFuzzSections(const std::vector<std::string>& sections);

// Returns a folder private to this process for the files of one input, emptied on each call.
std::filesystem::path FreshFuzzDir();

// Writes `bytes` to `path`, creating its folder.
void WriteFuzzFile(const std::filesystem::path& path, const std::string& bytes);

// Writes `bytes` to `path` unless they are empty (an absent optional file).
void WriteFuzzFileIfAny(const std::filesystem::path& path, const std::string& bytes);

// The targets (each documented in its registration in fuzz_targets.cc).
int FuzzKaptureSensors(const uint8_t* data, size_t size);
int FuzzKaptureRigs(const uint8_t* data, size_t size);
int FuzzKaptureTrajectories(const uint8_t* data, size_t size);
int FuzzKaptureRecords(const uint8_t* data, size_t size);
int FuzzColmapText(const uint8_t* data, size_t size);
int FuzzColmapBinary(const uint8_t* data, size_t size);
int FuzzTumList(const uint8_t* data, size_t size);
int FuzzTumGroundtruth(const uint8_t* data, size_t size);
int FuzzPcd(const uint8_t* data, size_t size);
int FuzzNpy(const uint8_t* data, size_t size);
int FuzzKaptureDepth(const uint8_t* data, size_t size);
int FuzzFlo(const uint8_t* data, size_t size);
int FuzzPgm(const uint8_t* data, size_t size);
int FuzzPngGray(const uint8_t* data, size_t size);
int FuzzPredJson(const uint8_t* data, size_t size);
int FuzzSplit(const uint8_t* data, size_t size);
int FuzzPackManifest(const uint8_t* data, size_t size);

}  // namespace dnd::fuzz

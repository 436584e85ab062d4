// The CSV dialect of kapture text files (kapture_format.adoc, "Text files").
//
// A kapture text file is UTF-8; its first line is "# kapture format: X.Y" (the version may
// differ between the files of one capture: only sensors.txt's is authoritative); every other
// line starting with '#' and every blank line is ignored; values are separated by commas and
// spaces around commas are ignored. Real files add leading spaces before the first field, omit
// the final newline, or end with CRLF; all of that is accepted here.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace dnd {

// One data row of a kapture text file with its 1-based line number.
struct KaptureRow {
  int line = 0;
  std::vector<std::string> fields;
};

// The data rows of one kapture text file.
struct KaptureTable {
  std::filesystem::path path;
  // The version from the "# kapture format: X.Y" header, "" when the file has none.
  std::string version;
  std::vector<KaptureRow> rows;

  // Returns "path:line" for error messages.
  std::string Where(const KaptureRow& row) const;
};

// Reads a kapture text file; throws dnd::Error naming the file when it cannot be read.
KaptureTable ReadKaptureTable(const std::filesystem::path& path);

// Parses field `index` of `row` as an int64; throws dnd::Error "path:line: ..." when malformed.
int64_t KaptureInt(const KaptureTable& table, const KaptureRow& row, size_t index,
                   const char* what);

// Parses field `index` of `row` as a finite double (e-notation allowed); throws dnd::Error
// "path:line: ..." when malformed.
double KaptureDouble(const KaptureTable& table, const KaptureRow& row, size_t index,
                     const char* what);

// Throws dnd::Error "path:line: expected at least N fields, got M" when `row` is too short.
void KaptureRequireFields(const KaptureTable& table, const KaptureRow& row, size_t min_fields,
                          const char* what);

}  // namespace dnd

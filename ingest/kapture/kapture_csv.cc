#include "ingest/kapture/kapture_csv.h"

#include <cmath>

#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

std::string KaptureTable::Where(const KaptureRow& row) const {
  return StrCat(path.string(), ":", row.line);
}

KaptureTable ReadKaptureTable(const std::filesystem::path& path) {
  KaptureTable table;
  table.path = path;
  const std::vector<std::string> lines = ReadLines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    std::string_view line = Trim(lines[i]);
    // A UTF-8 byte order mark on the first line.
    if (i == 0 && StartsWith(line, "\xEF\xBB\xBF")) line.remove_prefix(3);
    if (line.empty()) continue;
    if (line.front() == '#') {
      const std::string_view marker = "kapture format:";
      const size_t pos = line.find(marker);
      if (table.version.empty() && pos != std::string_view::npos) {
        table.version = std::string(Trim(line.substr(pos + marker.size())));
      }
      continue;
    }
    KaptureRow row;
    row.line = static_cast<int>(i + 1);
    row.fields = SplitAndTrim(line, ',');
    table.rows.push_back(std::move(row));
  }
  return table;
}

void KaptureRequireFields(const KaptureTable& table, const KaptureRow& row, size_t min_fields,
                          const char* what) {
  if (row.fields.size() < min_fields) {
    Fail(table.Where(row), ": ", what, ": expected at least ", min_fields, " fields, got ",
         row.fields.size());
  }
}

int64_t KaptureInt(const KaptureTable& table, const KaptureRow& row, size_t index,
                   const char* what) {
  KaptureRequireFields(table, row, index + 1, what);
  const std::optional<int64_t> value = ParseInt64(row.fields[index]);
  if (!value) {
    Fail(table.Where(row), ": ", what, ": '", row.fields[index], "' is not an integer");
  }
  return *value;
}

double KaptureDouble(const KaptureTable& table, const KaptureRow& row, size_t index,
                     const char* what) {
  KaptureRequireFields(table, row, index + 1, what);
  const std::optional<double> value = ParseDouble(row.fields[index]);
  if (!value || !std::isfinite(*value)) {
    Fail(table.Where(row), ": ", what, ": '", row.fields[index], "' is not a finite number");
  }
  return *value;
}

}  // namespace dnd

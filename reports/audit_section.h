// The ground-truth audit on the HTML report: when `dnd audit gt` (or `audit sparse`) wrote its
// AUDIT.json beside a split, as SPLIT/audit_gt.json (SPLIT/audit_sparse.json), the report shows
// it: per region (F, B), per depth bin and per person-speed bin, coverage and the shares within
// and beyond 5 % / 10 % (fields in ingest/audit/gt_audit.h).
#pragma once

#include <filesystem>
#include <string>

#include "reports/html_report.h"

namespace dnd {

// File names of the audits a report looks for inside a split folder.
inline constexpr const char* kGtAuditFileName = "audit_gt.json";
inline constexpr const char* kSparseAuditFileName = "audit_sparse.json";

// Adds a section for the AUDIT.json at `path` to `report`; returns false (and adds nothing)
// when the file does not exist. Throws dnd::Error naming the file when it is not an audit.
bool AddAuditSection(const std::filesystem::path& path, HtmlReport* report);

}  // namespace dnd

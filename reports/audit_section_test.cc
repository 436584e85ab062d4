// Tests of the audit section of the HTML report.
#include "reports/audit_section.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

TEST(AuditSection, ShowsCoveredBucketsAndSkipsEmptyOnes) {
  const fs::path dir = fs::temp_directory_path() / "dnd_audit_section_test";
  fs::remove_all(dir);
  CreateDirectories(dir);
  WriteFileAtomic(dir / "audit_gt.json", R"({"kind": "gt", "frames": 3, "buckets": [
    {"region": "F", "bin_kind": "all", "bin": "all", "covered": 10, "coverage": 0.0916,
     "within_5": 0.989, "within_10": 0.992, "far_10": 0.006, "near_10": 0.0021,
     "median_rel_abs": 0.0041},
    {"region": "F", "bin_kind": "speed", "bin": "1.3+", "covered": 0, "coverage": 0}]})");
  HtmlReport report("t");
  EXPECT_TRUE(AddAuditSection(dir / "audit_gt.json", &report));
  const std::string html = report.Html();
  EXPECT_NE(html.find("9.16 %"), std::string::npos);
  EXPECT_NE(html.find("99.20 %"), std::string::npos);
  EXPECT_EQ(html.find("1.3+"), std::string::npos);
  EXPECT_FALSE(AddAuditSection(dir / "missing.json", &report));
  WriteFileAtomic(dir / "bad.json", R"({"kind": 1})");
  EXPECT_THROW(AddAuditSection(dir / "bad.json", &report), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dnd

#include "reports/report_tables.h"

#include <cmath>
#include <cstdio>

#include "metrics/compare.h"
#include "util/error.h"

namespace dnd {

namespace {

constexpr int kTableRegions[2] = {kRegionFB, kRegionF};

std::string Interval(double low, double high) {
  return "[" + FormatMetric(low) + ", " + FormatMetric(high) + "]";
}

// True when `value` is the best of `column` (lowest error or highest delta).
bool IsBest(double value, const std::vector<double>& column, bool higher_is_better) {
  if (!std::isfinite(value)) return false;
  for (double other : column) {
    if (std::isfinite(other) && (higher_is_better ? other > value : other < value)) return false;
  }
  return true;
}

}  // namespace

std::vector<MetricField> PaperMetricFields() {
  const std::vector<MetricField>& all = MetricFields();
  return std::vector<MetricField>(all.begin(), all.begin() + 7);
}

std::string FormatMetric(double value) {
  if (!std::isfinite(value)) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3f", value);
  return buffer;
}

void AddResultsTable(const std::vector<EvaluationResult>& results, HtmlReport* report) {
  const std::vector<MetricField> fields = PaperMetricFields();
  std::vector<std::string> header = {"method"};
  for (const MetricField& field : fields) header.push_back(field.heading);
  header.push_back("images F+B / F");
  std::vector<std::vector<HtmlCell>> rows;
  for (const EvaluationResult& result : results) {
    std::vector<HtmlCell> row;
    row.push_back(TextCell(result.method));
    for (const MetricField& field : fields) {
      HtmlCell cell;
      std::string line1, line2;
      for (int region : kTableRegions) {
        std::vector<double> column;
        for (const EvaluationResult& other : results) {
          column.push_back(other.regions[region].mean.*field.member);
        }
        const RegionSummary& summary = result.regions[region];
        const double mean = summary.mean.*field.member;
        const std::string text = summary.num_images == 0 ? "-" : FormatMetric(mean);
        const bool best = summary.num_images > 0 && results.size() > 1 &&
                          IsBest(mean, column, field.higher_is_better);
        if (!line1.empty()) line1 += " / ";
        line1 += best ? "<span class=\"best\">" + text + "</span>" : text;
        const std::string interval =
            Interval(summary.ci_low.*field.member, summary.ci_high.*field.member);
        if (!line2.empty()) line2 += " / ";
        line2 += interval;
        if (!cell.tooltip.empty()) cell.tooltip += "; ";
        cell.tooltip +=
            std::string(RegionName(region)) + " " + text + ", 95 % interval " + interval;
      }
      cell.html = line1 + "<span class=\"ci\">" + line2 + "</span>";
      cell.sort_value = result.regions[kRegionFB].mean.*field.member;
      row.push_back(cell);
    }
    HtmlCell count;
    count.html = std::to_string(result.regions[kRegionFB].num_images) + " / " +
                 std::to_string(result.regions[kRegionF].num_images);
    count.sort_value = static_cast<double>(result.regions[kRegionFB].num_images);
    row.push_back(count);
    rows.push_back(row);
  }
  report->AddSortableTable(header, rows);
}

void AddComparisonMatrix(const std::vector<EvaluationResult>& results, size_t reference,
                         HtmlReport* report) {
  Check(reference < results.size(), "report: reference method ", reference, " of ", results.size());
  const EvaluationResult& ref = results[reference];
  const std::vector<MetricField> fields = PaperMetricFields();
  std::vector<std::string> header = {"method - " + ref.method};
  for (const MetricField& field : fields) header.push_back(field.heading);
  std::vector<std::vector<HtmlCell>> rows;
  std::vector<std::string> refused;
  for (size_t m = 0; m < results.size(); ++m) {
    if (m == reference) continue;
    Comparison comparison;
    try {
      comparison = CompareResults(ref, results[m], ref.bootstrap);
    } catch (const Error& e) {
      refused.push_back(results[m].method + ": " + e.what());
      continue;
    }
    std::vector<HtmlCell> row;
    row.push_back(TextCell(results[m].method));
    for (size_t f = 0; f < fields.size(); ++f) {
      HtmlCell cell;
      for (int region : kTableRegions) {
        const std::vector<MetricDifference>& differences = comparison.differences[region];
        std::string text = "-";
        std::string css;
        if (f < differences.size() && comparison.num_images[region] > 0) {
          const MetricDifference& d = differences[f];
          char buffer[32];
          std::snprintf(buffer, sizeof(buffer), "%+.3f", d.difference);
          text = buffer;
          if (d.significant) css = d.b_better ? "better" : "worse";
          if (!cell.tooltip.empty()) cell.tooltip += "; ";
          cell.tooltip += std::string(RegionName(region)) + " " + text + ", 95 % interval " +
                          Interval(d.ci_low, d.ci_high) +
                          (d.significant ? (d.b_better ? ", better" : ", worse") : "");
          if (region == kRegionFB) cell.sort_value = d.difference;
        }
        if (!cell.html.empty()) cell.html += " / ";
        cell.html += css.empty() ? text : "<span class=\"" + css + "\">" + text + "</span>";
      }
      row.push_back(cell);
    }
    rows.push_back(row);
  }
  if (!rows.empty()) report->AddSortableTable(header, rows);
  for (const std::string& line : refused) report->AddParagraph("not compared: " + line);
}

}  // namespace dnd

// The tables of the report's index: the paper's table (F+B / F per cell, the 95 % bootstrap
// interval as a second line and on hover, the best value per column and region in bold), and
// the `dnd compare` matrix of paired differences against a reference method.
#pragma once

#include <string>
#include <vector>

#include "metrics/evaluate.h"
#include "reports/html_report.h"

namespace dnd {

// The paper's seven metrics (Abs Rel ... delta < 1.25^3), in table order.
std::vector<MetricField> PaperMetricFields();

// Formats a metric value as the tables show it ("-" for NaN).
std::string FormatMetric(double value);

// Adds the results table of `results` (one row per method) to `report`.
void AddResultsTable(const std::vector<EvaluationResult>& results, HtmlReport* report);

// Adds the paired differences (method - reference, per region F+B / F) of every other method
// against `results[reference]`; cells whose interval excludes 0 are marked better or worse.
// Methods that cannot be paired (other image sets, protocols) are listed with the reason.
void AddComparisonMatrix(const std::vector<EvaluationResult>& results, size_t reference,
                         HtmlReport* report);

}  // namespace dnd

// Text and CSV views of evaluation results: the paper's table, the counts, per-image rows.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "metrics/eval_result.h"

namespace dnd {

// Returns the paper's table: one row per result, columns Abs Rel, Sq Rel, RMSE, RMSE log,
// delta1..3, each cell "F+B / F" (per-image means), then the conventions of the first result
// and each result's image counts. Results with different protocols are flagged.
std::string FormatTable(const std::vector<EvaluationResult>& results);

// Returns the counts as printed after a table (evaluated, missing, invalid predictions...).
std::string FormatCounts(const EvaluationResult& result);

// Writes one CSV row per image and region: frame_id, region, in_average, num_pixels, metrics.
void WritePerImageCsv(const std::filesystem::path& path, const EvaluationResult& result);

}  // namespace dnd

// The plots of the report's index, inline SVG from RESULT.json contents only (and the split's
// per-frame crowd density): error per ground-truth depth bin (F and B), per-image error against
// crowd density with trend lines, and per-method histograms of per-image Abs Rel.
#pragma once

#include <string>
#include <vector>

#include "core/split.h"
#include "metrics/evaluate.h"

namespace dnd {

// Grouped bars of Abs Rel and RMSE per depth bin, for F and for B (one bar per method); empty
// when no result has depth bins (RESULT.json from before `dnd eval --depth-bins`).
std::string DepthBinPlotsHtml(const std::vector<EvaluationResult>& results);

// Per-image F+B Abs Rel against the frame's crowd density (share of person pixels, %), one
// colour and dashed least-squares line per method.
std::string CrowdDensityPlotHtml(const std::vector<EvaluationResult>& results, const Split& split);

// One histogram of per-image F+B Abs Rel per method, on a shared x range.
std::string AbsRelHistogramsHtml(const std::vector<EvaluationResult>& results);

}  // namespace dnd

// The report's qualitative grid, as the paper's figure: one row per frame with rgb, sparse
// input, ground truth, then each method's prediction and its error map, at full size; one depth
// range per row, shown as a colour bar in metres. Default rows are the frames with the largest
// spread between methods; the chosen frames are listed in qualitative_frames.txt.
//
// qualitative_frames.txt: a comment line, then one line per row: frame id, a tab, the spread
// (max - min over methods of the per-image F+B Abs Rel; with one method, its Abs Rel).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "reports/frame_views.h"
#include "reports/html_report.h"
#include "reports/point_cloud_view.h"

namespace dnd {

// A frame id and its spread between methods.
struct FrameSpread {
  std::string frame_id;
  double spread = 0;
};

// Returns the `count` frames with the largest spread of F+B Abs Rel between `results` (frames
// in the F+B average of at least two methods; with one method, its largest errors), largest
// first, ties in the first result's order.
std::vector<FrameSpread> LargestSpreadFrames(const std::vector<EvaluationResult>& results,
                                             size_t count);

// Writes the grid's images for `rows` into out_dir/examples/, the list into
// out_dir/qualitative_frames.txt, and adds the grid to `report`, each row followed by its 3D
// views from `views_3d` (by frame id; may be empty). Frames not in the split are skipped with
// a note.
void AddQualitativeGrid(const Split& split, const std::vector<FrameSpread>& rows,
                        const std::vector<FigureMethod>& methods,
                        const std::map<std::string, FrameViews3d>& views_3d,
                        const std::filesystem::path& out_dir, HtmlReport* report);

}  // namespace dnd

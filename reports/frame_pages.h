// The report's per-frame drill-down pages: for every evaluated frame, frames/<name>.html with
// every method's F+B, F and B metrics, one composite image frames/<name>.jpg (tiles of at most
// 128x96: rgb, sparse, ground truth, then each method's prediction and error map, labelled),
// the frame's colour bars, its 3D views when it has some, and links to the previous and next frame and the index.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "reports/frame_views.h"
#include "reports/point_cloud_view.h"

namespace dnd {

// Options of WriteFramePages().
struct FramePageOptions {
  // Largest tile of the composite, pixels.
  int tile_width = 128;
  int tile_height = 96;
  // JPEG quality of the composite (1..100).
  int jpeg_quality = 85;
  // Worker threads over frames (0: hardware concurrency).
  int threads = 0;
  // Title prefix of every page.
  std::string title = "dnd evaluation";
  // The 3D views of some frames (WriteExampleViews3d()), shown on their pages; may be null.
  const std::map<std::string, FrameViews3d>* views_3d = nullptr;
};

// Returns the HTML of one frame's 3D views: the PNGs and links to the .vtp files, with paths
// relative to the report folder prefixed by `prefix` (e.g. "../" from frames/).
std::string Views3dHtml(const FrameViews3d& views, const std::string& prefix);

// Writes the pages of every frame that a result evaluated (split order) into out_dir/frames/;
// returns frame id -> page path relative to out_dir.
std::map<std::string, std::string> WriteFramePages(const Split& split,
                                                   const std::vector<EvaluationResult>& results,
                                                   const std::vector<FigureMethod>& methods,
                                                   const FramePageOptions& options,
                                                   const std::filesystem::path& out_dir);

// Returns, per method, links to its `count` frames of largest F+B Abs Rel (pages as returned by
// WriteFramePages), as HTML.
std::string WorstFramesHtml(const std::vector<EvaluationResult>& results,
                            const std::map<std::string, std::string>& pages, size_t count);

}  // namespace dnd

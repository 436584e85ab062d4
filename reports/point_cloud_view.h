// The report's 3D views (VTK): each qualitative-grid frame's ground truth and every method's
// prediction back-projected to RGB-coloured point clouds (reports/point_cloud.h), the
// prediction and the ground truth rendered side by side into one PNG from a viewpoint above and
// behind the camera (so that depth errors on people show as displaced silhouettes), and every
// cloud written as .vtp for ParaView.
//
// Files, next to the grid's images:
//   examples/<name>_gt.vtp        the ground truth's cloud
//   examples/<name>_m<k>.vtp      method k's cloud
//   examples/<name>_m<k>_3d.png   method k (left) and the ground truth (right)
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "reports/frame_views.h"
#include "reports/point_cloud.h"
#include "reports/render_display.h"

namespace dnd {

// Options of the 3D views.
struct PointCloudViewOptions {
  // Width of each of the two views, pixels (the height follows the frame's aspect ratio).
  int view_width = 512;
  // Most points per cloud (.vtp and render); a pixel stride in x and y keeps within it.
  int64_t max_points = 100000;
  // The viewpoint: behind and above the camera by these fractions of the median ground-truth
  // depth, looking at the point on the optical axis at that depth.
  double behind_fraction = 0.35;
  double above_fraction = 0.25;
  int point_size_px = 2;
  RenderDisplayOptions display;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// The background of the views (RGB); every other pixel shows a point.
inline constexpr std::array<uint8_t, 3> kViewBackground = {36, 38, 44};

// Renders two clouds side by side (`left` in the left half) from one viewpoint: `camera`'s
// vertical field of view, placed behind and above the camera relative to `target_depth_m`.
class PointCloudPairRenderer {
 public:
  // `display` must outlive the renderer and be ok().
  PointCloudPairRenderer(const RenderDisplay& display, const PointCloudViewOptions& options);
  ~PointCloudPairRenderer();
  PointCloudPairRenderer(const PointCloudPairRenderer&) = delete;
  PointCloudPairRenderer& operator=(const PointCloudPairRenderer&) = delete;

  // Returns the image (2 x view_width wide). Throws dnd::Error with VTK's message when VTK
  // reports an error.
  RgbImage Render(const PointCloud& left, const PointCloud& right, const Camera& camera,
                  double target_depth_m);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The 3D views of one frame (paths relative to the report folder).
struct FrameViews3d {
  // PNG path and caption (plain text), one per method with a prediction of the frame.
  std::vector<std::pair<std::string, std::string>> images;
  // .vtp paths: the ground truth's first.
  std::vector<std::string> clouds;
};

// What WriteExampleViews3d() wrote.
struct ExampleViews3d {
  // By frame id.
  std::map<std::string, FrameViews3d> frames;
  // One line on why PNG views are missing (no display, VTK error); empty when all rendered.
  std::string note;
  // Where they were rendered (RenderDisplay::description()); empty when nowhere.
  std::string display;
};

// Writes the 3D views of `frame_ids` (file names: SafeFileNames(frame_ids), as the qualitative
// grid's) into out_dir/examples/. Frames not in the split or without ground truth are skipped.
// When no display can be had or VTK fails, the .vtp files are still written and `note` says
// why the PNGs are missing. Throws dnd::Error only when a depth map cannot be read or a file
// cannot be written.
ExampleViews3d WriteExampleViews3d(const Split& split, const std::vector<std::string>& frame_ids,
                                   const std::vector<FigureMethod>& methods,
                                   const PointCloudViewOptions& options,
                                   const std::filesystem::path& out_dir);

}  // namespace dnd

// Classical depth-completion baselines: the floor any learned method must beat.
//
// Every baseline takes a sparse depth map (z-depth in metres, 0 = no value) and returns a
// dense map of the same size; pixels it cannot fill stay 0 (only when there is no sparse
// point at all).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/image.h"

namespace dnd {

// Each pixel takes the depth of the nearest sparse point (Euclidean distance, OpenCV's 5x5
// distance-transform approximation).
DepthMap NearestNeighbourFill(const DepthMap& sparse);

// Linear interpolation over a Delaunay triangulation of the sparse points (OpenCV Subdiv2D,
// points at pixel centres); pixels outside the convex hull take the nearest point's depth.
DepthMap DelaunayLinearFill(const DepthMap& sparse);

// Options of IP-Basic.
struct IpBasicOptions {
  // Inversion constant (depth -> max_depth - depth); raised to max(sparse) + 1 when needed.
  double max_depth_m = 100.0;
  // Extend each column's top-most value to the top of the image (KITTI LiDAR; off indoors).
  bool extrapolate_top = false;
  // "bilateral" (5, sigma colour 1.5, sigma space 2.0) or "gaussian" (5x5).
  std::string blur = "bilateral";
  // Large-hole fills (31x31 dilation) repeated until no hole is left, at most this many times.
  int max_large_fill_iterations = 20;
};

// IP-Basic (Ku, Harakeh, Waslander 2018, "In Defense of Classical Image Processing"), the
// "fill_in_fast" variant: invert, 5x5 diamond dilation, 5x5 closing, 7x7 hole fill, optional
// top extension, 31x31 large-hole fill, 5x5 median, 5x5 bilateral/Gaussian blur, invert back.
// Deviation: the large-hole fill is repeated until the map is dense, because indoor SfM points
// are much sparser than a 64-beam LiDAR.
DepthMap IpBasicFill(const DepthMap& sparse, const IpBasicOptions& options = IpBasicOptions());

// Options of the colour-guided fill.
struct JointBilateralOptions {
  // Colour similarity sigma in 8-bit RGB units.
  double sigma_colour = 20.0;
  // Window radius = radius_factor * sqrt(pixels / points), clamped to [2, 64]; sigma space is
  // half the radius.
  double radius_factor = 1.5;
};

// Colour-guided joint-bilateral fill: each pixel is the average of the sparse points in its
// window weighted by spatial distance and colour similarity to the pixel; measured pixels keep
// their value; pixels no point reaches take the nearest point's depth.
DepthMap JointBilateralFill(const DepthMap& sparse, const RgbImage& rgb,
                            const JointBilateralOptions& options = JointBilateralOptions());

// A baseline by name, for `dnd baseline --method NAME`.
struct BaselineMethod {
  std::string name;
  std::string summary;
  bool needs_rgb = false;
  std::function<DepthMap(const DepthMap& sparse, const RgbImage* rgb)> run;
};

// Returns the baselines: nearest, delaunay, ip_basic, bilateral.
const std::vector<BaselineMethod>& BaselineMethods();

// Returns the baseline called `name`; throws dnd::Error listing the names otherwise.
const BaselineMethod& FindBaselineMethod(const std::string& name);

}  // namespace dnd

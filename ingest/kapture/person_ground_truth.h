// The person-instance test of the ground truth (issue 12): on the pixels of one person
// instance, only the points of the instance's nearest depth cluster are the person; the others
// are the background seen through the gaps of a moving person's accumulated sweeps.
//
// Clustering: an instance's kept points sorted by depth are cut wherever consecutive depths
// differ by more than max(cluster_gap_m, cluster_gap_rel * depth); the instance's cluster is
// the nearest one holding at least max(min_cluster_points, min_cluster_share * points) points
// (so that a few noisy returns in front do not win). Points of the instance outside that
// cluster's range, widened by the occlusion tolerance, are dropped.
//
// Band: a walking person's returns from other moments of the window land beside the mask. On
// background pixels within band_m (at the instance's depth, in pixels f * band_m / depth) of an
// instance, points whose depth falls in that instance's cluster range are dropped.
//
// Size bound: a person's mask cannot lie farther than the depth at which a body of at most
// max_width_m x max_height_m would cover it (PersonMaxDepths()); the instance's points beyond
// that depth take no part in the clustering and are dropped. A LiDAR mounted above the camera
// sees over a person close in front onto the floor and walls beyond, which from the camera lie
// on the person's mask and can outnumber the person's own returns there.
//
// Fill: person pixels without a kept point take the depth of the instance's own surface: the
// record triangles (lidar_surface.h) whose three vertices are kept points of that instance's
// cluster, rasterised onto that instance's pixels only.
#pragma once

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "core/image.h"

namespace dnd {

// Options of the person-instance test.
struct PersonGroundTruthOptions {
  // Apply the test when a person mask is given.
  bool enabled = true;
  double cluster_gap_m = 0.3;
  double cluster_gap_rel = 0.05;
  int min_cluster_points = 2;
  double min_cluster_share = 0.1;
  // Fill person pixels from the instance's surface.
  bool fill = true;
  // Width of the band beside each instance, metres at the instance's depth (0 = no band test).
  double band_m = 0.15;
  // Size bound: widest and tallest extent of a person, metres (0 = no bound on that side).
  // The widest row counts the instance's pixels in it (gaps between limbs do not count).
  double max_width_m = 1.0;
  double max_height_m = 2.2;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// Depth range of an instance's nearest cluster, metres.
struct PersonDepthRange {
  float near_m = 0;
  float far_m = 0;
};

// Returns, per instance, the range of its nearest cluster among `instance_depths` (pairs of
// instance id and depth of one kept point on that instance's pixels).
std::map<uint16_t, PersonDepthRange> NearestPersonClusters(
    std::vector<std::pair<uint16_t, float>> instance_depths,
    const PersonGroundTruthOptions& options);

// Returns, per instance of `mask`, the largest depth (metres) at which a person of at most
// options.max_width_m x max_height_m covers it: min(focal_x_px * max_width_m / the instance's
// pixel count in its widest row, focal_y_px * max_height_m / the rows it spans); infinity when
// both bounds are off.
std::map<uint16_t, float> PersonMaxDepths(const InstanceMask& mask, double focal_x_px,
                                          double focal_y_px,
                                          const PersonGroundTruthOptions& options);

// For every pixel, the person instance whose mask is nearest (0 where there is none) and the
// distance to it in pixels (chamfer 3-4 distance / 3; 0 on person pixels).
struct NearestPersonMap {
  InstanceMask id;
  std::vector<float> distance_px;
};

// Computes NearestPersonMap of `mask` (two-pass chamfer transform with label propagation).
NearestPersonMap ComputeNearestPerson(const InstanceMask& mask);

}  // namespace dnd

// A Kinect v1-like depth sensor model for the TUM RGB-D output.
//
// Starting from the true z-depth of the colour camera (TUM depth is registered to colour),
// it removes what a structured-light sensor cannot measure and quantises the rest as the
// device does:
//   - range: only 0.5 .. 8 m is kept;
//   - projector shadows: the IR projector sits `baseline_m` to the right of the camera; a
//     pixel whose projector ray is blocked by nearer surfaces to its right gets no depth
//     (the hole band left of every foreground object);
//   - depth edges: pixels next to a jump of more than 4 % in depth are dropped with
//     probability 0.6;
//   - dark surfaces (albedo luminance < 0.08) and glossy panels (in blotches) give holes;
//     grazing surfaces (incidence cosine < 0.12) too;
//   - disparity d = focal_px * baseline_m / z gets Gaussian noise (disparity_noise_px) and is
//     rounded to 1/8 pixel; z = focal_px * baseline_m / d. With f = 580 px and b = 7.5 cm the
//     step is ~1.2 cm at 2 m and ~7 cm at 5 m.
#pragma once

#include <cstdint>

#include "core/camera.h"
#include "core/image.h"
#include "synth/scene.h"

namespace dnd {

// Parameters of the Kinect model.
struct KinectOptions {
  double focal_px = 580.0;
  double baseline_m = 0.075;
  double subpixel = 8.0;
  double disparity_noise_px = 0.05;
  double min_depth_m = 0.5;
  double max_depth_m = 8.0;
  // TUM stores depth * 5000 in a 16-bit PNG.
  double depth_factor = 5000.0;
};

// Returns the Kinect measurement of a render made with RenderSettings::surface_flags.
// `seed` seeds the noise and the random holes (per frame). `camera` is the render's camera.
DepthMap KinectDepth(const RenderOutput& truth, const Camera& camera, const KinectOptions& options,
                     uint64_t seed);

// Returns the depth quantised as the Kinect model does, without noise (for tests).
double KinectQuantize(double depth_m, const KinectOptions& options);

}  // namespace dnd

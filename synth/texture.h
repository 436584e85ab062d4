// Procedural textures of the synthetic scenes: value noise at several scales, tiles, posters,
// signs, shelves, and the clothing of people. Everything is a pure function of the surface
// coordinates and a seed, band-limited by the pixel footprint so that distant surfaces do not
// alias into flicker (features stay stable from frame to frame, as SIFT and COLMAP need).
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "synth/scene_layout.h"

namespace dnd {

// Where a ray hit a flat face of a box, in the face's own coordinates (metres).
struct SurfaceCoords {
  // Horizontal (or first) and vertical (or second) coordinate on the face, from its centre.
  double u = 0.0;
  double v = 0.0;
  // Full extents of the face along u and v.
  double u_size = 1.0;
  double v_size = 1.0;
  // Side length of the pixel's footprint on the surface, metres (0: unlimited detail).
  double footprint_m = 0.0;
  // True on the top or bottom face of a box (u, v are then horizontal).
  bool horizontal = false;
};

// Returns lattice value noise in [0, 1] at (x, y) (one octave, wavelength 1).
float ValueNoise(double x, double y, uint32_t seed);

// Returns fractal value noise in [0, 1]: `octaves` octaves from `wavelength_m` down by
// factors of 2, each faded out when its wavelength falls below ~3 footprints.
float FractalNoise(double u, double v, uint32_t seed, double wavelength_m, int octaves,
                   double footprint_m);

// Returns the albedo (linear RGB in [0, 1]) of a material at a point of a face.
Eigen::Vector3f MaterialAlbedo(const Material& material, const SurfaceCoords& coords);

// Returns the albedo of a body part of `person` at `point_in_person` (the person's own frame:
// x forward, y left, z up from the floor between the feet).
Eigen::Vector3f PersonAlbedo(const PersonSpec& person, int part,
                             const Eigen::Vector3d& point_in_person, double footprint_m);

}  // namespace dnd

// The description of a synthetic scene: static boxes with procedural materials and
// articulated people with their motion. Presets build one (synth/presets.h); tests may build
// their own with known answers (a single wall, one walking person, ...).
//
// World frame: metres, z up (world_up = (0, 0, 1)), the floor at z = 0.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace dnd {

// Procedural surface patterns (synth/texture.h evaluates them).
enum class MaterialKind {
  kPlain,    // uniform colour: a textureless wall
  kNoise,    // concrete / stone: value noise at several scales
  kTiles,    // square tiles with grout and per-tile colour variation
  kPoster,   // a poster or advert: random shapes, stripes and text-like bars
  kSign,     // a dark sign with bright text-like blocks
  kGlossy,   // a dark glossy panel (specular highlight; Kinect holes)
  kShelf,    // shop shelf: shelf boards with rows of coloured products
  kCeiling,  // ceiling panels with light strips
  kStripes,  // wood or metal stripes (stairs, benches)
};

// A material: pattern, base colour (linear RGB in [0, 1]), feature scale and seed.
struct Material {
  MaterialKind kind = MaterialKind::kPlain;
  Eigen::Vector3f base_rgb = Eigen::Vector3f(0.7f, 0.7f, 0.7f);
  // Characteristic size of the pattern in metres (tile size, product width, ...).
  double scale_m = 0.5;
  // Varies the pattern between surfaces with the same kind.
  uint32_t pattern_seed = 0;
};

// A box rotated about the vertical axis: the building block of the static scene.
struct SceneBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  // Full extents along the box's own x, y, z axes, metres.
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  // Rotation about world z, radians (the box's x axis is at this angle from world x).
  double yaw_rad = 0.0;
  Material material;
  // What the box is ("floor", "pillar", "poster", ...), written to scene.json.
  std::string kind;
};

// An articulated person: body shape, clothing and motion.
//
// Walking people move along `path` (a polyline on the floor) at `speed_mps`, going back and
// forth (ping-pong) between its ends, starting at arc length `path_offset_m` at t = 0; their
// legs and arms swing with a gait cycle tied to the distance walked. Standing people stay at
// `stand_xy` facing `stand_yaw_rad` and sway slightly.
struct PersonSpec {
  // Instance id written to masks (>= 1, unique within the scene).
  int id = 1;
  double height_m = 1.7;
  // Width scale of the body (0.8 slim .. 1.3 broad).
  double build = 1.0;
  Eigen::Vector3f shirt_rgb = Eigen::Vector3f(0.2f, 0.3f, 0.6f);
  Eigen::Vector3f trousers_rgb = Eigen::Vector3f(0.15f, 0.15f, 0.2f);
  Eigen::Vector3f skin_rgb = Eigen::Vector3f(0.8f, 0.6f, 0.5f);
  Eigen::Vector3f hair_rgb = Eigen::Vector3f(0.1f, 0.07f, 0.05f);
  // 0 plain, 1 horizontal stripes, 2 checks, 3 noise print.
  int shirt_pattern = 0;
  bool long_sleeves = true;
  uint32_t pattern_seed = 0;

  bool walking = true;
  std::vector<Eigen::Vector2d> path;
  double speed_mps = 1.2;
  double path_offset_m = 0.0;
  // Gait phase at arc length 0, radians.
  double gait_phase_rad = 0.0;
  Eigen::Vector2d stand_xy = Eigen::Vector2d::Zero();
  double stand_yaw_rad = 0.0;
  // Whether this person was placed close to the rig on purpose (reported in scene.json).
  std::string role = "walker";
};

// A whole scene.
struct SceneLayout {
  // Preset name ("metro", "store", or a test's own).
  std::string name = "custom";
  std::vector<SceneBox> boxes;
  std::vector<PersonSpec> people;
  // Axis-aligned bounds of the walkable area [x_min, x_max] x [y_min, y_max].
  Eigen::Vector4d floor_bounds = Eigen::Vector4d(-50, 50, -50, 50);
  double ceiling_height_m = 4.0;
};

}  // namespace dnd

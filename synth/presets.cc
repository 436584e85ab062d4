#include "synth/presets.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "synth/people.h"
#include "synth/random.h"
#include "util/error.h"

namespace dnd {

namespace {

constexpr double kPi = 3.14159265358979323846;

class LayoutBuilder {
 public:
  LayoutBuilder(SceneLayout* layout, uint64_t seed) : layout_(layout), rng_(seed) {}

  Rng& rng() { return rng_; }

  uint32_t NextSeed() { return static_cast<uint32_t>(rng_.Next()); }

  Material Make(MaterialKind kind, Eigen::Vector3f rgb, double scale = 0.5) {
    Material material;
    material.kind = kind;
    material.base_rgb = rgb;
    material.scale_m = scale;
    material.pattern_seed = NextSeed();
    return material;
  }

  void Box(const Eigen::Vector3d& center, const Eigen::Vector3d& size, const Material& material,
           const std::string& kind, double yaw = 0.0) {
    SceneBox box;
    box.center = center;
    box.size = size;
    box.yaw_rad = yaw;
    box.material = material;
    box.kind = kind;
    layout_->boxes.push_back(box);
  }

  // A box resting on the floor, from (x0, y0) to (x1, y1), `height` tall.
  void FloorBox(double x0, double y0, double x1, double y1, double height, const Material& material,
                const std::string& kind) {
    Box(Eigen::Vector3d((x0 + x1) / 2, (y0 + y1) / 2, height / 2),
        Eigen::Vector3d(std::abs(x1 - x0), std::abs(y1 - y0), height), material, kind);
  }

  Eigen::Vector3f RandomPastel() {
    return Eigen::Vector3f(static_cast<float>(rng_.Uniform(0.55, 0.9)),
                           static_cast<float>(rng_.Uniform(0.55, 0.9)),
                           static_cast<float>(rng_.Uniform(0.5, 0.85)));
  }

  // A wall face along x at y = `y` (facing -sign*y into the room), split into segments with
  // varied materials and posters.
  void WallAlongX(double x0, double x1, double y, double sign, double height, bool store) {
    double x = x0;
    while (x < x1 - 0.01) {
      const double length = std::min(x1 - x, rng_.Uniform(3.0, 8.0));
      const double u = rng_.Uniform();
      Material material;
      std::string kind = "wall";
      if (u < 0.25) {
        material = Make(MaterialKind::kPlain, RandomPastel());
        kind = "wall_textureless";
      } else if (u < 0.37) {
        material = Make(MaterialKind::kGlossy, Eigen::Vector3f(0.18f, 0.2f, 0.24f));
        kind = "wall_glossy";
      } else if (u < 0.7) {
        material = Make(MaterialKind::kTiles, RandomPastel(), rng_.Uniform() < 0.5 ? 0.3 : 0.15);
      } else {
        material = Make(MaterialKind::kNoise, Eigen::Vector3f(0.6f, 0.58f, 0.55f));
      }
      Box(Eigen::Vector3d(x + length / 2, y + sign * 0.15, height / 2),
          Eigen::Vector3d(length, 0.3, height), material, kind);
      // Posters or shop signs on textured segments.
      if (kind == "wall" || (store && kind == "wall_glossy")) {
        double px = x + rng_.Uniform(0.3, 1.0);
        while (px + 1.0 < x + length) {
          const double w = rng_.Uniform(0.9, 1.6);
          const double h = rng_.Uniform(1.2, 2.0);
          if (px + w > x + length - 0.2) break;
          if (rng_.Uniform() < 0.8) {
            Box(Eigen::Vector3d(px + w / 2, y - sign * 0.015, 0.6 + h / 2 + rng_.Uniform(0, 0.4)),
                Eigen::Vector3d(w, 0.03, h), Make(MaterialKind::kPoster, RandomPastel()), "poster");
          }
          px += w + rng_.Uniform(0.4, 1.5);
        }
      }
      if (store && rng_.Uniform() < 0.7) {
        Box(Eigen::Vector3d(x + length / 2, y - sign * 0.03, height - 0.45),
            Eigen::Vector3d(length * 0.8, 0.06, 0.5),
            Make(MaterialKind::kSign, Eigen::Vector3f(0.05f, 0.08f, 0.2f)), "shop_sign");
      }
      x += length;
    }
  }

  void WallAlongY(double y0, double y1, double x, double sign, double height) {
    Box(Eigen::Vector3d(x + sign * 0.15, (y0 + y1) / 2, height / 2),
        Eigen::Vector3d(0.3, y1 - y0, height),
        Make(MaterialKind::kNoise, Eigen::Vector3f(0.55f, 0.55f, 0.58f)), "wall");
    for (double y = y0 + 1.0; y + 1.5 < y1; y += rng_.Uniform(2.0, 3.5)) {
      const double w = rng_.Uniform(1.0, 1.5);
      Box(Eigen::Vector3d(x - sign * 0.015, y + w / 2, 1.6), Eigen::Vector3d(0.03, w, 1.6),
          Make(MaterialKind::kPoster, RandomPastel()), "poster");
    }
  }

 private:
  SceneLayout* layout_;
  Rng rng_;
};

void BuildMetro(LayoutBuilder& b, SceneLayout* layout) {
  const double length = 80, half_width = 7, height = 4.5;
  layout->floor_bounds = Eigen::Vector4d(0, length, -half_width, half_width);
  layout->ceiling_height_m = height;
  b.Box(Eigen::Vector3d(length / 2, 0, -0.05), Eigen::Vector3d(length, 2 * half_width, 0.1),
        b.Make(MaterialKind::kTiles, Eigen::Vector3f(0.62f, 0.6f, 0.55f), 0.6), "floor");
  b.Box(Eigen::Vector3d(length / 2, 0, height + 0.05), Eigen::Vector3d(length, 2 * half_width, 0.1),
        b.Make(MaterialKind::kCeiling, Eigen::Vector3f(0.8f, 0.8f, 0.78f), 0.6), "ceiling");
  b.WallAlongX(0, length, half_width, 1, height, false);
  b.WallAlongX(0, length, -half_width, -1, height, false);
  b.WallAlongY(-half_width, half_width, 0, -1, height);
  b.WallAlongY(-half_width, half_width, length, 1, height);
  // Pillars in two rows, some wrapped in adverts.
  for (double x = 8; x < length - 4; x += 8) {
    for (double y : {-3.5, 3.5}) {
      const bool tiled = b.rng().Uniform() < 0.5;
      b.Box(Eigen::Vector3d(x, y, height / 2), Eigen::Vector3d(0.8, 0.8, height),
            tiled ? b.Make(MaterialKind::kTiles, b.RandomPastel(), 0.2)
                  : b.Make(MaterialKind::kNoise, Eigen::Vector3f(0.65f, 0.63f, 0.6f)),
            "pillar");
      if (b.rng().Uniform() < 0.6) {
        for (double side : {-1.0, 1.0}) {
          b.Box(Eigen::Vector3d(x + side * 0.415, y, 1.7), Eigen::Vector3d(0.03, 0.7, 1.5),
                b.Make(MaterialKind::kPoster, b.RandomPastel()), "poster");
        }
      }
    }
  }
  // Hanging signs across the concourse.
  for (double x = 10; x < length; x += 12) {
    b.Box(Eigen::Vector3d(x, 0, 3.4), Eigen::Vector3d(0.08, 2.4, 0.5),
          b.Make(MaterialKind::kSign, Eigen::Vector3f(0.04f, 0.1f, 0.3f)), "sign");
  }
  // Turnstiles across the hall, with gaps for the rig's lanes.
  const double gate_x = 40;
  for (double y = -6.4; y <= 6.4; y += 1.0) {
    if (std::abs(y + 1.0) < 0.9 || std::abs(y - 1.5) < 0.9 || std::abs(std::abs(y) - 3.5) < 0.6)
      continue;
    b.Box(Eigen::Vector3d(gate_x, y, 0.5), Eigen::Vector3d(1.2, 0.22, 1.0),
          b.Make(MaterialKind::kGlossy, Eigen::Vector3f(0.5f, 0.52f, 0.55f)), "turnstile");
    b.Box(Eigen::Vector3d(gate_x - 0.35, y, 1.02), Eigen::Vector3d(0.3, 0.2, 0.04),
          b.Make(MaterialKind::kSign, Eigen::Vector3f(0.1f, 0.3f, 0.1f)), "turnstile_panel");
  }
  // Stairs going up along the right wall.
  for (int step = 0; step < 14; ++step) {
    const double x0 = 58 + step * 0.3;
    b.FloorBox(x0, -6.9, x0 + 0.3, -4.6, 0.17 * (step + 1),
               b.Make(MaterialKind::kStripes, Eigen::Vector3f(0.55f, 0.5f, 0.45f), 0.3), "stairs");
  }
  b.FloorBox(58, -4.6, 62.2, -4.55, 1.0 + 0.17 * 14,
             b.Make(MaterialKind::kGlossy, Eigen::Vector3f(0.3f, 0.35f, 0.4f)), "stairs_railing");
  // Benches and kiosks along the walls, a few bins.
  for (double x = 5; x < length - 5; x += b.rng().Uniform(7, 12)) {
    const double y = (b.rng().Uniform() < 0.5 ? 1 : -1) * 6.45;
    if (x > 56 && x < 64 && y < 0) continue;
    b.FloorBox(x, y - 0.25, x + 2.0, y + 0.25, 0.45,
               b.Make(MaterialKind::kStripes, Eigen::Vector3f(0.6f, 0.42f, 0.25f), 0.1), "bench");
  }
  for (double x : {22.0, 50.0}) {
    b.FloorBox(x, 4.6, x + 2.2, 6.6, 2.5, b.Make(MaterialKind::kShelf, b.RandomPastel()), "kiosk");
    b.Box(Eigen::Vector3d(x + 1.1, 4.585, 1.6), Eigen::Vector3d(2.0, 0.03, 1.4),
          b.Make(MaterialKind::kPoster, b.RandomPastel()), "poster");
  }
  for (double x = 12; x < length; x += 16) {
    b.FloorBox(x, -2.7, x + 0.45, -2.25, 0.9,
               b.Make(MaterialKind::kGlossy, Eigen::Vector3f(0.25f, 0.3f, 0.25f)), "bin");
    b.FloorBox(x + 3, 2.4, x + 3.9, 2.95, 1.9,
               b.Make(MaterialKind::kSign, Eigen::Vector3f(0.5f, 0.1f, 0.1f)), "vending_machine");
  }
}

void BuildStore(LayoutBuilder& b, SceneLayout* layout) {
  const double length = 60, half_width = 10, height = 3.6;
  layout->floor_bounds = Eigen::Vector4d(0, length, -half_width, half_width);
  layout->ceiling_height_m = height;
  b.Box(Eigen::Vector3d(length / 2, 0, -0.05), Eigen::Vector3d(length, 2 * half_width, 0.1),
        b.Make(MaterialKind::kTiles, Eigen::Vector3f(0.82f, 0.8f, 0.76f), 0.5), "floor");
  b.Box(Eigen::Vector3d(length / 2, 0, height + 0.05), Eigen::Vector3d(length, 2 * half_width, 0.1),
        b.Make(MaterialKind::kCeiling, Eigen::Vector3f(0.88f, 0.88f, 0.86f), 0.6), "ceiling");
  b.WallAlongX(0, length, half_width, 1, height, true);
  b.WallAlongX(0, length, -half_width, -1, height, true);
  b.WallAlongY(-half_width, half_width, 0, -1, height);
  b.WallAlongY(-half_width, half_width, length, 1, height);
  // Aisles of shelves parallel to the main aisle (|y| < 1.9 stays free).
  for (double y : {-7.4, -4.9, -2.4, 2.4, 4.9, 7.4}) {
    for (double x = 5; x + 5 < length; x += 8) {
      const double tall = std::abs(y) > 6 ? 2.2 : 1.7;
      b.FloorBox(x, y - 0.3, x + 6, y + 0.3, tall, b.Make(MaterialKind::kShelf, b.RandomPastel()),
                 "shelf");
      if (b.rng().Uniform() < 0.5) {
        b.Box(Eigen::Vector3d(x + 0.03, y, tall + 0.25), Eigen::Vector3d(0.06, 0.6, 0.4),
              b.Make(MaterialKind::kSign, Eigen::Vector3f(0.6f, 0.05f, 0.05f)), "aisle_sign");
      }
    }
  }
  // Displays and counters in the cross aisles.
  for (double x = 12; x + 5 < length; x += 16) {
    b.FloorBox(x, 3.2, x + 1.2, 4.1, 0.9, b.Make(MaterialKind::kShelf, b.RandomPastel()),
               "display");
    b.FloorBox(x + 6, -4.1, x + 7.6, -3.2, 1.05,
               b.Make(MaterialKind::kGlossy, Eigen::Vector3f(0.35f, 0.3f, 0.28f)), "counter");
  }
  // Pillars on the main aisle's edges.
  for (double x = 9; x < length; x += 16) {
    for (double y : {-1.75, 1.75}) {
      b.Box(Eigen::Vector3d(x, y, height / 2), Eigen::Vector3d(0.5, 0.5, height),
            b.Make(MaterialKind::kPlain, Eigen::Vector3f(0.9f, 0.9f, 0.88f)), "pillar_textureless");
    }
  }
  // Hanging banners.
  for (double x = 6; x < length; x += 9) {
    b.Box(Eigen::Vector3d(x, 0, 2.9), Eigen::Vector3d(0.04, 1.4, 0.7),
          b.Make(MaterialKind::kPoster, b.RandomPastel()), "banner");
  }
}

struct Lane {
  double x0, x1, y0, radius, speed;
};

Lane LaneOf(const SceneLayout& layout) {
  if (layout.name == "store") return {4.0, 54.0, -0.6, 0.6, 0.9};
  return {4.0, 74.0, -1.0, 1.25, 1.0};
}

// Does a disc of `radius` at `p` overlap a box that blocks walking?
bool Blocks(const SceneBox& box) {
  if (box.kind == "floor" || box.kind == "ceiling" || box.kind == "poster" || box.kind == "sign" ||
      box.kind == "banner" || box.kind == "shop_sign" || box.kind == "aisle_sign" ||
      box.kind == "turnstile_panel") {
    return false;
  }
  return box.center.z() - box.size.z() / 2 < 1.8;
}

bool InsideObstacle(const SceneLayout& layout, const Eigen::Vector2d& p, double radius) {
  for (const SceneBox& box : layout.boxes) {
    if (!Blocks(box)) continue;
    const double c = std::cos(box.yaw_rad), s = std::sin(box.yaw_rad);
    const Eigen::Vector2d d = p - box.center.head<2>();
    const double lx = c * d.x() + s * d.y(), ly = -s * d.x() + c * d.y();
    if (std::abs(lx) < box.size.x() / 2 + radius && std::abs(ly) < box.size.y() / 2 + radius) {
      return true;
    }
  }
  return false;
}

// The free interval [lo, hi] of s along p + s * dir around s = 0 for a disc of `radius`.
bool FreeInterval(const SceneLayout& layout, const Eigen::Vector2d& p, const Eigen::Vector2d& dir,
                  double radius, double* lo, double* hi) {
  *lo = -60;
  *hi = 60;
  for (const SceneBox& box : layout.boxes) {
    if (!Blocks(box)) continue;
    const double c = std::cos(box.yaw_rad), s = std::sin(box.yaw_rad);
    const Eigen::Vector2d d = p - box.center.head<2>();
    const double ox = c * d.x() + s * d.y(), oy = -s * d.x() + c * d.y();
    const double dx = c * dir.x() + s * dir.y(), dy = -s * dir.x() + c * dir.y();
    const double hx = box.size.x() / 2 + radius, hy = box.size.y() / 2 + radius;
    double t0 = -1e9, t1 = 1e9;
    auto slab = [&](double o, double dd, double h) {
      if (std::abs(dd) < 1e-12) {
        if (std::abs(o) >= h) {
          t0 = 1;
          t1 = 0;
        }
        return;
      }
      double a = (-h - o) / dd, bb = (h - o) / dd;
      if (a > bb) std::swap(a, bb);
      t0 = std::max(t0, a);
      t1 = std::min(t1, bb);
    };
    slab(ox, dx, hx);
    slab(oy, dy, hy);
    if (t0 >= t1) continue;
    if (t0 <= 0 && t1 >= 0) return false;
    if (t1 < 0) *lo = std::max(*lo, t1);
    if (t0 > 0) *hi = std::min(*hi, t0);
  }
  return true;
}

Eigen::Vector3f SkinTone(Rng& rng) {
  const float t = static_cast<float>(rng.Uniform());
  return Eigen::Vector3f(0.95f - 0.6f * t, 0.75f - 0.5f * t, 0.62f - 0.45f * t);
}

Eigen::Vector3f ClothColor(Rng& rng, bool bright) {
  if (!bright && rng.Uniform() < 0.5) {
    const float g = static_cast<float>(rng.Uniform(0.05, 0.35));
    return Eigen::Vector3f(g, g, g * static_cast<float>(rng.Uniform(0.9, 1.3)));
  }
  return Eigen::Vector3f(static_cast<float>(rng.Uniform(0.05, 0.95)),
                         static_cast<float>(rng.Uniform(0.05, 0.9)),
                         static_cast<float>(rng.Uniform(0.05, 0.9)));
}

PersonSpec RandomPerson(Rng& rng, int id) {
  PersonSpec person;
  person.id = id;
  person.height_m = rng.Uniform() < 0.06 ? rng.Uniform(1.1, 1.35) : rng.Uniform(1.55, 1.92);
  person.build = rng.Uniform(0.85, 1.25);
  person.shirt_rgb = ClothColor(rng, true);
  person.trousers_rgb = ClothColor(rng, false);
  person.skin_rgb = SkinTone(rng);
  const double hair = rng.Uniform();
  person.hair_rgb = hair < 0.6    ? Eigen::Vector3f(0.06f, 0.05f, 0.04f)
                    : hair < 0.85 ? Eigen::Vector3f(0.3f, 0.18f, 0.1f)
                                  : Eigen::Vector3f(0.7f, 0.65f, 0.55f);
  person.shirt_pattern = rng.UniformInt(4);
  person.long_sleeves = rng.Uniform() < 0.6;
  person.pattern_seed = static_cast<uint32_t>(rng.Next());
  person.gait_phase_rad = rng.Uniform(0, 2 * kPi);
  return person;
}

bool KeepsClearOfRig(const PersonSpec& person, const RigTrajectory& trajectory, double duration_s,
                     double clearance_m) {
  for (double t = 0; t <= duration_s + 0.25; t += 0.05) {
    const Eigen::Vector3d rig = trajectory.WorldFromRig(t).translation;
    const Eigen::Vector3d p = PersonStateAt(person, t).position;
    if ((rig.head<2>() - p.head<2>()).norm() < clearance_m) return false;
  }
  return true;
}

}  // namespace

std::vector<std::string> SynthPresetNames() { return {"metro", "store"}; }

double PresetDefaultCrowdShare(const std::string& preset) {
  if (preset == "metro") return 0.13;
  if (preset == "store") return 0.07;
  Fail("synth: unknown preset '", preset, "' (expected metro or store)");
}

SceneLayout MakePresetStaticLayout(const std::string& preset, uint64_t seed) {
  SceneLayout layout;
  layout.name = preset;
  LayoutBuilder builder(&layout,
                        HashCombine(seed, preset == "metro" ? 0x6d6574726fULL : 0x73746f7265ULL));
  if (preset == "metro") {
    BuildMetro(builder, &layout);
  } else if (preset == "store") {
    BuildStore(builder, &layout);
  } else {
    Fail("synth: unknown preset '", preset, "' (expected metro or store)");
  }
  return layout;
}

std::function<Rigid3d(double)> PresetRigPath(const SceneLayout& layout) {
  const Lane lane = LaneOf(layout);
  return [lane](double t) {
    const double straight = lane.x1 - lane.x0;
    const double semi = kPi * lane.radius;
    const double total = 2 * straight + 2 * semi;
    double m = std::fmod(lane.speed * t, total);
    if (m < 0) m += total;
    Eigen::Vector2d position;
    double heading;
    if (m < straight) {
      position = Eigen::Vector2d(lane.x0 + m, lane.y0);
      heading = 0;
    } else if (m < straight + semi) {
      const double theta = (m - straight) / lane.radius;
      position = Eigen::Vector2d(lane.x1 + lane.radius * std::sin(theta),
                                 lane.y0 + lane.radius - lane.radius * std::cos(theta));
      heading = theta;
    } else if (m < 2 * straight + semi) {
      position = Eigen::Vector2d(lane.x1 - (m - straight - semi), lane.y0 + 2 * lane.radius);
      heading = kPi;
    } else {
      const double theta = (m - 2 * straight - semi) / lane.radius;
      position = Eigen::Vector2d(lane.x0 - lane.radius * std::sin(theta),
                                 lane.y0 + lane.radius + lane.radius * std::cos(theta));
      heading = kPi + theta;
    }
    // A gentle lateral wander and sway, as a walking operator or robot.
    const double wander_period = 11.0, wander = 0.2;
    const double w = wander * std::sin(2 * kPi * t / wander_period);
    const double w_rate = wander * 2 * kPi / wander_period * std::cos(2 * kPi * t / wander_period);
    const Eigen::Vector2d left(-std::sin(heading), std::cos(heading));
    position += w * left;
    const double yaw =
        heading + std::atan2(w_rate, lane.speed) + 0.04 * std::sin(2 * kPi * t / 4.3);
    const double pitch = 0.006 * std::sin(2 * kPi * t * 1.7);
    const double roll = 0.005 * std::sin(2 * kPi * t * 1.1 + 0.5);
    Rigid3d world_from_rig;
    world_from_rig.rotation =
        Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                           Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
    world_from_rig.translation = Eigen::Vector3d(position.x(), position.y(), 0.0);
    return world_from_rig;
  };
}

std::vector<PersonSpec> MakeCrowdCandidates(const SceneLayout& layout,
                                            const RigTrajectory& trajectory, double duration_s,
                                            uint64_t seed, int count) {
  const bool store = layout.name == "store";
  Rng rng(HashCombine(seed, 0x63726f7764ULL));
  std::vector<PersonSpec> people;
  const double rig_speed = LaneOf(layout).speed;
  int attempts = 0;
  while (static_cast<int>(people.size()) < count && attempts < 200 * std::max(1, count)) {
    ++attempts;
    const double tau = rng.Uniform(0, std::max(duration_s, 1e-3));
    const Rigid3d world_from_rig = trajectory.WorldFromRig(tau);
    const Eigen::Vector3d forward3 = world_from_rig.rotation * Eigen::Vector3d::UnitX();
    Eigen::Vector2d forward(forward3.x(), forward3.y());
    forward.normalize();
    const Eigen::Vector2d left(-forward.y(), forward.x());
    const Eigen::Vector2d rig = world_from_rig.translation.head<2>();
    const double role_draw = rng.Uniform();
    const double far = store ? 1.3 : 0.15;
    const double side = rng.Uniform() < 0.5 ? -1.0 : 1.0;
    PersonSpec person = RandomPerson(rng, static_cast<int>(people.size()) + 1);
    std::vector<PersonSpec> group;
    if (role_draw < (store ? 0.45 : 0.15)) {
      // Standing: alone or in a group of 2-3 facing each other.
      const double along = 1.0 + 14.0 * far * std::pow(rng.Uniform(), 1.4);
      const double lateral = side * (1.0 + (store ? 5.0 : 4.0) * rng.Uniform());
      const Eigen::Vector2d center = rig + along * forward + lateral * left;
      const int size = 1 + rng.UniformInt(store ? 3 : 2);
      const double start_angle = rng.Uniform(0, 2 * kPi);
      for (int k = 0; k < size; ++k) {
        PersonSpec member = k == 0 ? person : RandomPerson(rng, 0);
        const double angle = start_angle + 2 * kPi * k / size;
        const double r = size == 1 ? 0.0 : 0.45;
        member.walking = false;
        member.stand_xy = center + r * Eigen::Vector2d(std::cos(angle), std::sin(angle));
        member.stand_yaw_rad = size == 1 ? rng.Uniform(0, 2 * kPi) : angle + kPi;
        member.role = size == 1 ? "standing" : "group";
        group.push_back(member);
      }
    } else {
      double along, lateral, speed;
      Eigen::Vector2d direction;
      const double kind = rng.Uniform();
      if (kind < (store ? 0.35 : 0.75)) {
        person.role = "ahead";
        along = 1.2 + 10.0 * far * rng.Uniform() * rng.Uniform();
        lateral = side * (0.3 + 2.6 * rng.Uniform());
        speed = rig_speed * rng.Uniform(0.85, 1.35);
        direction = forward;
      } else if (kind < (store ? 0.8 : 0.85)) {
        person.role = "oncoming";
        along = 2.0 + 16.0 * far * rng.Uniform();
        lateral = side * (0.7 + 3.2 * rng.Uniform());
        speed = rng.Uniform(0.9, 1.5);
        direction = -forward;
      } else {
        person.role = "crossing";
        along = 2.5 + 10.0 * far * rng.Uniform();
        lateral = side * 2.0 * rng.Uniform();
        speed = rng.Uniform(0.8, 1.4);
        direction = side * left;
      }
      const Eigen::Vector2d reference = rig + along * forward + lateral * left;
      double lo = 0, hi = 0;
      if (!FreeInterval(layout, reference, direction, 0.3, &lo, &hi)) continue;
      lo += 0.05;
      hi -= 0.05;
      if (hi - lo < 3.0) continue;
      person.walking = true;
      person.speed_mps = speed;
      person.path = {reference + lo * direction, reference + hi * direction};
      // At t = tau the person is at `reference`, i.e. at arc length -lo.
      person.path_offset_m = -lo - speed * tau;
      group.push_back(person);
    }
    bool ok = true;
    for (const PersonSpec& member : group) {
      if (!member.walking && InsideObstacle(layout, member.stand_xy, 0.3)) ok = false;
      if (ok && !KeepsClearOfRig(member, trajectory, duration_s, member.walking ? 0.6 : 0.9))
        ok = false;
      // Standing people must not stand on another person's spot.
      for (const PersonSpec& other : people) {
        if (ok && !member.walking && !other.walking &&
            (other.stand_xy - member.stand_xy).norm() < 0.5) {
          ok = false;
        }
      }
    }
    if (!ok) continue;
    for (PersonSpec& member : group) {
      if (static_cast<int>(people.size()) >= count) break;
      member.id = static_cast<int>(people.size()) + 1;
      people.push_back(member);
    }
  }
  return people;
}

SceneLayout MakePresetLayout(const std::string& preset, uint64_t seed, double duration_s,
                             int num_people) {
  SceneLayout layout = MakePresetStaticLayout(preset, seed);
  const RigTrajectory trajectory =
      RigTrajectory::Sample(PresetRigPath(layout), duration_s + 0.5, 0.01);
  layout.people = MakeCrowdCandidates(layout, trajectory, duration_s, seed, num_people);
  return layout;
}

}  // namespace dnd

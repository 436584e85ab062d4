#include "synth/texture.h"

#include <algorithm>
#include <cmath>

#include "synth/people.h"
#include "synth/random.h"

namespace dnd {

namespace {

inline uint32_t Hash2i(int64_t x, int64_t y, uint32_t seed) {
  uint32_t h =
      seed ^ (static_cast<uint32_t>(x) * 0x8da6b343u) ^ (static_cast<uint32_t>(y) * 0xd8163841u);
  h = (h ^ (h >> 16)) * 0x85ebca6bu;
  h = (h ^ (h >> 13)) * 0xc2b2ae35u;
  return h ^ (h >> 16);
}

inline float Unit(uint32_t h) { return static_cast<float>(h >> 8) * (1.0f / 16777216.0f); }

inline double Smooth(double t) { return t * t * (3 - 2 * t); }

inline float Clamp01(float x) { return std::min(1.0f, std::max(0.0f, x)); }

Eigen::Vector3f Clamp01(const Eigen::Vector3f& c) {
  return Eigen::Vector3f(Clamp01(c.x()), Clamp01(c.y()), Clamp01(c.z()));
}

// A saturated random colour from a hash.
Eigen::Vector3f HashColor(uint32_t h) {
  const float hue = Unit(h) * 6.0f;
  const float sat = 0.45f + 0.55f * Unit(h * 747796405u + 1u);
  const float val = 0.35f + 0.65f * Unit(h * 2891336453u + 7u);
  const int sector = static_cast<int>(hue) % 6;
  const float f = hue - std::floor(hue);
  const float p = val * (1 - sat), q = val * (1 - sat * f), t = val * (1 - sat * (1 - f));
  switch (sector) {
    case 0:
      return {val, t, p};
    case 1:
      return {q, val, p};
    case 2:
      return {p, val, t};
    case 3:
      return {p, q, val};
    case 4:
      return {t, p, val};
    default:
      return {val, p, q};
  }
}

// 1 inside a band of width `width` around multiples of `period`, anti-aliased by footprint.
float GridLine(double x, double period, double width, double footprint) {
  if (footprint > width) return static_cast<float>(std::min(1.0, width / period * 1.5));
  const double m = x - period * std::floor(x / period);
  const double d = std::min(m, period - m);
  return d < width / 2 ? 1.0f : 0.0f;
}

// The pattern of a poster at normalised coordinates s, t in [0, 1].
Eigen::Vector3f PosterPattern(uint32_t seed, double s, double t, double u, double v,
                              double footprint) {
  Rng rng(HashCombine(seed, 0x705732ULL));
  Eigen::Vector3f color = HashColor(static_cast<uint32_t>(rng.Next()));
  color = 0.35f * color + Eigen::Vector3f::Constant(0.55f * static_cast<float>(rng.Uniform()));
  const int num_shapes = 7 + rng.UniformInt(6);
  for (int i = 0; i < num_shapes; ++i) {
    const int type = rng.UniformInt(4);
    const double cx = rng.Uniform(), cy = rng.Uniform();
    const double size = rng.Uniform(0.08, 0.35);
    const Eigen::Vector3f shape_color = HashColor(static_cast<uint32_t>(rng.Next()));
    bool inside = false;
    if (type == 0) {
      const double aspect = rng.Uniform(0.7, 1.4);
      inside = (s - cx) * (s - cx) + (t - cy) * (t - cy) * aspect < size * size * 0.5;
    } else if (type == 1) {
      const double w = size * rng.Uniform(0.5, 1.5);
      inside = std::abs(s - cx) < w / 2 && std::abs(t - cy) < size / 2;
    } else if (type == 2) {
      const double period = rng.Uniform(0.03, 0.09);
      const double angle = rng.Uniform(0, 3.14159);
      const double along = (s - cx) * std::cos(angle) + (t - cy) * std::sin(angle);
      inside = std::abs(t - cy) < size / 2 && std::abs(s - cx) < size &&
               std::fmod(std::abs(along), period) < period / 2;
    } else {
      // A ring.
      const double r = std::sqrt((s - cx) * (s - cx) + (t - cy) * (t - cy));
      inside = r < size * 0.6 && r > size * 0.35;
    }
    if (inside) color = shape_color;
  }
  // Text-like lines near the bottom.
  if (t > 0.72 && t < 0.94) {
    const int row = static_cast<int>((t - 0.72) / 0.055);
    const double row_t = (t - 0.72) - row * 0.055;
    const int cell = static_cast<int>(s * 34);
    if (row_t < 0.035 && s > 0.06 && s < 0.94 && (Hash2i(cell, row, seed) & 3u) != 0u &&
        footprint < 0.02) {
      color =
          (seed & 1u) ? Eigen::Vector3f(0.05f, 0.05f, 0.08f) : Eigen::Vector3f(0.95f, 0.95f, 0.9f);
    }
  }
  const float grain = FractalNoise(u, v, seed ^ 0x51u, 0.15, 3, footprint);
  return Clamp01(color * (0.85f + 0.3f * grain));
}

}  // namespace

float ValueNoise(double x, double y, uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double tx = Smooth(x - fx), ty = Smooth(y - fy);
  const float a = Unit(Hash2i(ix, iy, seed));
  const float b = Unit(Hash2i(ix + 1, iy, seed));
  const float c = Unit(Hash2i(ix, iy + 1, seed));
  const float d = Unit(Hash2i(ix + 1, iy + 1, seed));
  const double top = a + (b - a) * tx;
  const double bottom = c + (d - c) * tx;
  return static_cast<float>(top + (bottom - top) * ty);
}

float FractalNoise(double u, double v, uint32_t seed, double wavelength_m, int octaves,
                   double footprint_m) {
  double sum = 0, norm = 0, amplitude = 1, wavelength = wavelength_m;
  for (int octave = 0; octave < octaves; ++octave) {
    double weight = 1.0;
    if (footprint_m > 0) weight = std::clamp((wavelength / footprint_m - 2.0) / 2.0, 0.0, 1.0);
    const double value =
        weight > 0 ? ValueNoise(u / wavelength, v / wavelength, seed + 101u * octave) : 0.5;
    sum += amplitude * (weight * value + (1 - weight) * 0.5);
    norm += amplitude;
    amplitude *= 0.6;
    wavelength *= 0.5;
  }
  return static_cast<float>(sum / norm);
}

Eigen::Vector3f MaterialAlbedo(const Material& material, const SurfaceCoords& c) {
  const Eigen::Vector3f& base = material.base_rgb;
  const uint32_t seed = material.pattern_seed;
  const double fp = c.footprint_m;
  switch (material.kind) {
    case MaterialKind::kPlain: {
      // Textureless: a faint large-scale shading only.
      const float n = ValueNoise(c.u / 6.0, c.v / 6.0, seed);
      return Clamp01(base * (0.97f + 0.06f * n));
    }
    case MaterialKind::kNoise: {
      const float coarse = FractalNoise(c.u, c.v, seed, 1.2, 3, fp);
      const float fine = FractalNoise(c.u, c.v, seed ^ 0x9u, 0.12, 4, fp);
      const float spots = FractalNoise(c.u, c.v, seed ^ 0x33u, 0.04, 2, fp);
      const float k = 0.45f + 0.7f * coarse * 0.5f + 0.6f * (fine - 0.5f) + 0.35f * (spots - 0.5f);
      const Eigen::Vector3f tint(1.0f + 0.1f * (coarse - 0.5f), 1.0f,
                                 1.0f - 0.1f * (coarse - 0.5f));
      return Clamp01(base.cwiseProduct(tint) * (k + 0.3f));
    }
    case MaterialKind::kTiles: {
      const double s = material.scale_m;
      const int64_t ix = static_cast<int64_t>(std::floor(c.u / s));
      const int64_t iy = static_cast<int64_t>(std::floor(c.v / s));
      const uint32_t h = Hash2i(ix, iy, seed);
      Eigen::Vector3f color = base * (0.8f + 0.4f * Unit(h));
      if ((seed & 1u) && ((ix + iy) & 1))
        color = color.cwiseProduct(Eigen::Vector3f(0.55f, 0.6f, 0.7f));
      if ((h & 31u) == 0u) color = HashColor(h) * 0.8f;
      const float grain = FractalNoise(c.u, c.v, seed ^ 0x77u, s / 3, 4, fp);
      const float speckle = FractalNoise(c.u, c.v, seed ^ 0x99u, 0.03, 2, fp);
      color *= 0.75f + 0.4f * grain + 0.3f * (speckle - 0.5f);
      const float line = std::max(GridLine(c.u, s, 0.012, fp), GridLine(c.v, s, 0.012, fp));
      return Clamp01(color * (1 - line) + Eigen::Vector3f(0.18f, 0.17f, 0.16f) * line);
    }
    case MaterialKind::kPoster: {
      const double s = std::clamp(c.u / c.u_size + 0.5, 0.0, 1.0);
      const double t = std::clamp(0.5 - c.v / c.v_size, 0.0, 1.0);
      // A frame around the poster.
      const double border = 0.04;
      if (std::abs(c.u) > c.u_size / 2 - border || std::abs(c.v) > c.v_size / 2 - border) {
        return Eigen::Vector3f(0.75f, 0.75f, 0.78f);
      }
      return PosterPattern(seed, s, t, c.u, c.v, fp);
    }
    case MaterialKind::kSign: {
      const double s = c.u / c.u_size + 0.5;
      const double t = 0.5 - c.v / c.v_size;
      Eigen::Vector3f color = base;
      const int cell = static_cast<int>(s * 24);
      const int row = static_cast<int>(t * 3);
      const double row_t = t * 3 - row;
      if (row_t > 0.2 && row_t < 0.8 && s > 0.12 && (Hash2i(cell, row, seed) % 3u) != 0u) {
        color = (seed & 2u) ? Eigen::Vector3f(0.95f, 0.85f, 0.2f)
                            : Eigen::Vector3f(0.95f, 0.95f, 0.95f);
      }
      const double dx = s - 0.06, dy = t - 0.5;
      if (dx * dx * 4 + dy * dy < 0.06) color = HashColor(seed * 31u + 5u);
      return color;
    }
    case MaterialKind::kGlossy: {
      const float n = FractalNoise(c.u, c.v, seed, 2.0, 2, fp);
      return Clamp01(base * (0.9f + 0.2f * n));
    }
    case MaterialKind::kShelf: {
      const double board = 0.42;
      const double vv = c.v + c.v_size / 2;  // height above the shelf's bottom
      const double m = vv - board * std::floor(vv / board);
      const int row = static_cast<int>(std::floor(vv / board));
      if (m < 0.035 || c.horizontal) return Eigen::Vector3f(0.55f, 0.55f, 0.58f);
      const uint32_t row_hash = Hash2i(row, 17, seed);
      const double width = 0.07 + 0.14 * Unit(row_hash);
      const int64_t col = static_cast<int64_t>(std::floor(c.u / width));
      const uint32_t h = Hash2i(col, row, seed);
      const double product_height = board * (0.5 + 0.4 * Unit(h * 3u + 1u));
      if (m > product_height) return Eigen::Vector3f(0.12f, 0.12f, 0.13f);  // shelf back
      const double cu = c.u / width - std::floor(c.u / width);
      if (cu < 0.06 || cu > 0.94) return Eigen::Vector3f(0.1f, 0.1f, 0.1f);
      Eigen::Vector3f color = HashColor(h);
      const double label_lo = product_height * 0.35, label_hi = product_height * 0.65;
      if (m > label_lo && m < label_hi) {
        color = HashColor(h ^ 0xabcdu) * 0.5f + Eigen::Vector3f::Constant(0.45f);
        if (cu > 0.2 && cu < 0.8 && fp < 0.01 &&
            (Hash2i(static_cast<int64_t>(cu * 8), row, h) & 1u)) {
          color = Eigen::Vector3f(0.08f, 0.08f, 0.1f);
        }
      }
      return Clamp01(color * (0.85f + 0.3f * FractalNoise(c.u, c.v, seed, 0.05, 2, fp)));
    }
    case MaterialKind::kCeiling: {
      const double s = material.scale_m;
      const double m = c.u - 4 * s * std::floor(c.u / (4 * s));
      if (m < 0.25) return Eigen::Vector3f(1.0f, 1.0f, 0.97f);  // light strip
      const int64_t iu = static_cast<int64_t>(std::floor(c.u / s));
      const int64_t iv = static_cast<int64_t>(std::floor(c.v / s));
      const uint32_t h = Hash2i(iu, iv, seed);
      // Panels differ slightly; some carry a vent grille or a sprinkler / detector.
      Eigen::Vector3f color = base * (0.82f + 0.3f * Unit(h));
      const double pu = c.u / s - std::floor(c.u / s), pv = c.v / s - std::floor(c.v / s);
      if ((h & 7u) == 0u && pu > 0.2 && pu < 0.8 && pv > 0.2 && pv < 0.8 &&
          GridLine(pv * s, 0.05, 0.02, fp) > 0.5f) {
        color *= 0.45f;
      } else if ((h & 7u) == 1u && (pu - 0.5) * (pu - 0.5) + (pv - 0.5) * (pv - 0.5) < 0.012) {
        color = (h & 8u) ? Eigen::Vector3f(0.85f, 0.2f, 0.15f) : Eigen::Vector3f(0.3f, 0.3f, 0.32f);
      }
      const float line = std::max(GridLine(c.u, s, 0.02, fp), GridLine(c.v, s, 0.02, fp));
      const float n = FractalNoise(c.u, c.v, seed, 0.3, 4, fp);
      return Clamp01(color * (0.8f + 0.4f * n) * (1 - 0.6f * line));
    }
    case MaterialKind::kStripes: {
      const double s = material.scale_m;
      const float n = FractalNoise(c.u * 0.2, c.v * 3.0, seed, 0.3, 4, fp);
      const float stripe = GridLine(c.horizontal ? c.u : c.v, s, s * 0.15, fp);
      return Clamp01(base * (0.7f + 0.6f * n) * (1 - 0.5f * stripe));
    }
  }
  return base;
}

Eigen::Vector3f PersonAlbedo(const PersonSpec& person, int part, const Eigen::Vector3d& p,
                             double footprint_m) {
  const double h = person.height_m;
  switch (part) {
    case kPartHead: {
      // Hair on the top and back of the head, skin in front.
      const double rel_z = p.z() - 0.925 * h;
      if (rel_z > 0.02 * h || (p.x() < -0.01 * h && rel_z > -0.04 * h)) return person.hair_rgb;
      // Eyes: two dark dots on the face.
      if (p.x() > 0.03 * h && std::abs(rel_z) < 0.01 * h &&
          std::abs(std::abs(p.y()) - 0.02 * h) < 0.008 * h) {
        return Eigen::Vector3f(0.1f, 0.08f, 0.07f);
      }
      return person.skin_rgb;
    }
    case kPartLowerArmLeft:
    case kPartLowerArmRight:
      if (!person.long_sleeves || p.z() < 0.42 * h) return person.skin_rgb;
      [[fallthrough]];
    case kPartTorso:
    case kPartUpperArmLeft:
    case kPartUpperArmRight: {
      Eigen::Vector3f color = person.shirt_rgb;
      const Eigen::Vector3f second = Eigen::Vector3f::Constant(1.0f) - 0.7f * person.shirt_rgb;
      switch (person.shirt_pattern) {
        case 1:
          if (GridLine(p.z(), 0.08, 0.035, footprint_m) > 0.5f) color = second;
          break;
        case 2:
          if ((static_cast<int64_t>(std::floor(p.z() / 0.06)) +
               static_cast<int64_t>(std::floor((p.x() + p.y()) / 0.06))) &
              1) {
            color = 0.5f * (color + second);
          }
          break;
        case 3:
          color *= 0.6f + 0.8f * FractalNoise(p.y() + p.x(), p.z(), person.pattern_seed, 0.12, 3,
                                              footprint_m);
          break;
        default:
          break;
      }
      // A logo on the chest of some shirts.
      if (part == kPartTorso && (person.pattern_seed & 3u) == 0u && p.x() > 0 &&
          std::abs(p.y()) < 0.04 * h && std::abs(p.z() - 0.72 * h) < 0.03 * h) {
        color = HashColor(person.pattern_seed);
      }
      return Clamp01(color);
    }
    case kPartFootLeft:
    case kPartFootRight:
      return Eigen::Vector3f(0.08f, 0.07f, 0.07f);
    default: {
      const float n =
          FractalNoise(p.y() + p.x(), p.z(), person.pattern_seed ^ 0x3u, 0.1, 2, footprint_m);
      return Clamp01(person.trousers_rgb * (0.85f + 0.3f * n));
    }
  }
}

}  // namespace dnd

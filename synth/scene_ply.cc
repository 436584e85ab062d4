#include "synth/scene_ply.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

#include "synth/people.h"
#include "util/error.h"

namespace dnd {

std::string ScenePly(const SceneLayout& layout) {
  struct Vertex {
    float x, y, z;
    uint8_t r, g, b;
  };
  std::vector<Vertex> vertices;
  std::vector<std::array<int32_t, 3>> faces;
  auto color = [](const Eigen::Vector3f& c, int k) {
    return static_cast<uint8_t>(std::clamp(c[k] * 255.0f, 0.0f, 255.0f));
  };
  for (const SceneBox& box : layout.boxes) {
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(box.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const int32_t base = static_cast<int32_t>(vertices.size());
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d local((k & 1 ? 0.5 : -0.5) * box.size.x(),
                                  (k & 2 ? 0.5 : -0.5) * box.size.y(),
                                  (k & 4 ? 0.5 : -0.5) * box.size.z());
      const Eigen::Vector3d p = box.center + r * local;
      vertices.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()),
                          static_cast<float>(p.z()), color(box.material.base_rgb, 0),
                          color(box.material.base_rgb, 1), color(box.material.base_rgb, 2)});
    }
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                             {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
      faces.push_back({base + q[0], base + q[1], base + q[2]});
      faces.push_back({base + q[0], base + q[2], base + q[3]});
    }
  }
  const UnitSphereMesh& sphere = GetUnitSphereMesh();
  std::vector<float> xyzw(static_cast<size_t>(PersonMeshNumVertices()) * 4);
  for (const PersonSpec& person : layout.people) {
    PersonMeshVertices(person, 0.0, xyzw.data());
    const int32_t base = static_cast<int32_t>(vertices.size());
    for (int k = 0; k < PersonMeshNumVertices(); ++k) {
      const int part = k / static_cast<int>(sphere.vertices.size());
      const Eigen::Vector3f c = part == kPartHead ? person.skin_rgb
                                : (part <= kPartLowerArmRight && part != kPartPelvis)
                                    ? person.shirt_rgb
                                    : person.trousers_rgb;
      vertices.push_back(
          {xyzw[4 * k], xyzw[4 * k + 1], xyzw[4 * k + 2], color(c, 0), color(c, 1), color(c, 2)});
    }
    for (int part = 0; part < kNumPersonParts; ++part) {
      for (const auto& tri : sphere.triangles) {
        const int32_t offset = base + part * static_cast<int32_t>(sphere.vertices.size());
        faces.push_back({offset + static_cast<int32_t>(tri[0]),
                         offset + static_cast<int32_t>(tri[1]),
                         offset + static_cast<int32_t>(tri[2])});
      }
    }
  }
  std::string out = StrCat(
      "ply\nformat binary_little_endian 1.0\ncomment dnd synth scene at t = 0\n", "element vertex ",
      vertices.size(),
      "\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n",
      "element face ", faces.size(), "\nproperty list uchar int vertex_indices\n", "end_header\n");
  for (const Vertex& v : vertices) {
    char bytes[15];
    std::memcpy(bytes, &v.x, 4);
    std::memcpy(bytes + 4, &v.y, 4);
    std::memcpy(bytes + 8, &v.z, 4);
    bytes[12] = static_cast<char>(v.r);
    bytes[13] = static_cast<char>(v.g);
    bytes[14] = static_cast<char>(v.b);
    out.append(bytes, 15);
  }
  for (const auto& f : faces) {
    char bytes[13];
    bytes[0] = 3;
    std::memcpy(bytes + 1, f.data(), 12);
    out.append(bytes, 13);
  }
  return out;
}

}  // namespace dnd

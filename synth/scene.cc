#include "synth/scene.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "synth/people.h"
#include "synth/scene_embree.h"
#include "util/error.h"

// SynthScene's construction (the static boxes as one Embree scene) and the people geometry of
// its time windows and snapshots. Tracing is in scene_trace.cc, rendering in scene_render.cc.

namespace dnd {

SynthScene::SynthScene(SceneLayout layout) : layout_(std::move(layout)), embree_(new EmbreeState) {
  for (size_t i = 0; i < layout_.people.size(); ++i) {
    Check(layout_.people[i].id >= 1 && layout_.people[i].id <= 65535, "synth: person ", i,
          " has instance id ", layout_.people[i].id, " (must be 1..65535)");
  }
  // One builder thread: the BVH (and thus tie-breaking between coplanar faces) is the same in
  // every run, whatever the number of rendering threads.
  embree_->device = rtcNewDevice("threads=1");
  Check(embree_->device != nullptr, "synth: cannot create an Embree device");
  embree_->static_scene = rtcNewScene(embree_->device);
  rtcSetSceneFlags(embree_->static_scene, RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(embree_->static_scene, RTC_BUILD_QUALITY_HIGH);
  box_rotations_.reserve(layout_.boxes.size());
  if (!layout_.boxes.empty()) {
    // Large faces are split into tiles of at most kTileM so that the BVH stays tight.
    constexpr double kTileM = 2.0;
    std::vector<float> vertices;
    std::vector<unsigned> indices;
    for (size_t b = 0; b < layout_.boxes.size(); ++b) {
      const SceneBox& box = layout_.boxes[b];
      Check(box.size.minCoeff() > 0, "synth: box ", b, " (", box.kind, ") has a non-positive size");
      const Eigen::Matrix3d rotation =
          Eigen::AngleAxisd(box.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      box_rotations_.push_back(rotation);
      const Eigen::Vector3d half = box.size / 2;
      for (int face = 0; face < 6; ++face) {
        const int a = kBoxFaceAxis[face];
        const int u_axis = (a + 1) % 3, v_axis = (a + 2) % 3;
        const int nu = std::max(1, static_cast<int>(std::ceil(box.size[u_axis] / kTileM)));
        const int nv = std::max(1, static_cast<int>(std::ceil(box.size[v_axis] / kTileM)));
        const unsigned base = static_cast<unsigned>(vertices.size() / 4);
        for (int j = 0; j <= nv; ++j) {
          for (int i = 0; i <= nu; ++i) {
            Eigen::Vector3d local;
            local[a] = kBoxFaceSign[face] * half[a];
            local[u_axis] = (-1.0 + 2.0 * i / nu) * half[u_axis];
            local[v_axis] = (-1.0 + 2.0 * j / nv) * half[v_axis];
            const Eigen::Vector3d world = box.center + rotation * local;
            vertices.insert(vertices.end(),
                            {static_cast<float>(world.x()), static_cast<float>(world.y()),
                             static_cast<float>(world.z()), 0.f});
          }
        }
        for (int j = 0; j < nv; ++j) {
          for (int i = 0; i < nu; ++i) {
            const unsigned v00 = base + static_cast<unsigned>(j * (nu + 1) + i);
            const unsigned v10 = v00 + 1, v01 = v00 + static_cast<unsigned>(nu + 1), v11 = v01 + 1;
            indices.insert(indices.end(), {v00, v10, v11, v00, v11, v01});
            for (int k = 0; k < 2; ++k) {
              prim_box_.push_back(static_cast<int>(b));
              prim_face_.push_back(static_cast<uint8_t>(face));
            }
          }
        }
      }
    }
    RTCGeometry geometry = rtcNewGeometry(embree_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* vertex_buffer = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                4 * sizeof(float), vertices.size() / 4));
    std::copy(vertices.begin(), vertices.end(), vertex_buffer);
    unsigned* index_buffer = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), indices.size() / 3));
    std::copy(indices.begin(), indices.end(), index_buffer);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(embree_->static_scene, geometry);
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(embree_->static_scene);
  CheckEmbreeDevice(embree_->device, "building the static scene");
}

SynthScene::~SynthScene() {
  {
    std::lock_guard<std::mutex> lock(windows_mutex_);
    windows_.clear();
  }
  embree_.reset();
}

std::shared_ptr<const SynthScene::Window> SynthScene::GetSnapshot(double time_s) const {
  std::lock_guard<std::mutex> lock(windows_mutex_);
  for (const auto& snapshot : snapshots_) {
    if (snapshot->start_s == time_s) return snapshot;
  }
  auto window = std::make_shared<Window>();
  window->start_s = time_s;
  BuildPeople(window.get(), 1);
  snapshots_.push_back(window);
  if (snapshots_.size() > 8) snapshots_.erase(snapshots_.begin());
  return window;
}

std::shared_ptr<const SynthScene::Window> SynthScene::GetWindow(double time_s,
                                                                int64_t* index) const {
  const int64_t w = static_cast<int64_t>(std::floor(time_s / kWindowSeconds));
  *index = w;
  std::lock_guard<std::mutex> lock(windows_mutex_);
  auto it = windows_.find(w);
  if (it != windows_.end()) return it->second;
  auto window = std::make_shared<Window>();
  window->start_s = w * kWindowSeconds;
  BuildPeople(window.get(), kWindowTimeSteps);
  windows_[w] = window;
  return window;
}

void SynthScene::BuildPeople(Window* window, int time_steps) const {
  window->scene = rtcNewScene(embree_->device);
  rtcSetSceneFlags(window->scene, RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(window->scene, RTC_BUILD_QUALITY_LOW);
  if (layout_.people.empty()) {
    rtcCommitScene(window->scene);
    return;
  }
  // All people in one mesh: triangle k belongs to person k / PersonMeshNumTriangles().
  const UnitSphereMesh& sphere = GetUnitSphereMesh();
  const int num_vertices = PersonMeshNumVertices();
  const int num_triangles = PersonMeshNumTriangles();
  const int sphere_vertices = static_cast<int>(sphere.vertices.size());
  const int sphere_triangles = static_cast<int>(sphere.triangles.size());
  const size_t num_people = layout_.people.size();
  RTCGeometry geometry = rtcNewGeometry(embree_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_LOW);
  if (time_steps > 1) rtcSetGeometryTimeStepCount(geometry, static_cast<unsigned>(time_steps));
  for (int step = 0; step < time_steps; ++step) {
    float* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, step, RTC_FORMAT_FLOAT3,
                                4 * sizeof(float), num_vertices * num_people));
    const double t = time_steps > 1 ? window->start_s + kWindowSeconds * step / (time_steps - 1)
                                    : window->start_s;
    for (size_t p = 0; p < num_people; ++p) {
      PersonMeshVertices(layout_.people[p], t, vertices + 4 * p * num_vertices);
    }
  }
  unsigned* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), num_triangles * num_people));
  for (size_t p = 0; p < num_people; ++p) {
    for (int part = 0; part < kNumPersonParts; ++part) {
      for (int k = 0; k < sphere_triangles; ++k) {
        for (int c = 0; c < 3; ++c) {
          indices[3 * (p * num_triangles + part * sphere_triangles + k) + c] =
              sphere.triangles[k][c] +
              static_cast<unsigned>(p * num_vertices + part * sphere_vertices);
        }
      }
    }
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(window->scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(window->scene);
  CheckEmbreeDevice(embree_->device, "building the people of a time window");
}

void SynthScene::ReleaseWindowsBefore(double time_s) const {
  std::lock_guard<std::mutex> lock(windows_mutex_);
  for (auto it = windows_.begin(); it != windows_.end();) {
    if ((it->first + 1) * kWindowSeconds < time_s) {
      it = windows_.erase(it);
    } else {
      ++it;
    }
  }
  snapshots_.erase(std::remove_if(snapshots_.begin(), snapshots_.end(),
                                  [time_s](const std::shared_ptr<const Window>& snapshot) {
                                    return snapshot->start_s < time_s;
                                  }),
                   snapshots_.end());
}

}  // namespace dnd

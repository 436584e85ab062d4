// SynthScene: ray casting of a SceneLayout with Embree, for the generator and for tests of
// other libraries that need scenes with exactly known answers.
//
// Usage (e.g. in an ingester's test):
//   SynthScene scene(PlanCapture(options).layout);   // the exact scene of a `dnd synth` run
//   SynthScene scene(MakePresetStaticLayout("metro", seed));  // its static part only
//   SynthScene scene(my_layout);                     // or a hand-made layout (a single wall...)
//   double z = scene.DepthAtPixel(camera, cam_from_world, {320.25, 240.5}, t,
//   /*static_only=*/true); DepthMap depth = scene.RenderDepth(camera, cam_from_world, t,
//   /*include_people=*/false); RayHit hit = scene.CastRay(origin_world, direction_world, t,
//   /*static_only=*/false);
//
// Geometry: static boxes (faces split into <= 2 m tiles) in one Embree scene; people as one
// motion-blurred triangle mesh per 0.1 s window (Embree time steps at the window's ends), so a
// ray at any time sees every person where it is at that time: vertices move linearly across
// the window, so a person's path is exact and swinging limbs deviate by < 1 cm from their
// articulated pose. Render() / RenderDepth() use a snapshot of the people at exactly `time_s`
// (faster to trace than the motion-blurred windows). Hits on static boxes are refined in double
// precision against the box's face plane, so depths of the static scene are exact to ~1e-12
// relative (a plane at 5 m reads 5 m, not 5 m +- float error). Pixel convention: COLMAP's (pixel
// centres at +0.5). Depth is z along the optical axis. All methods are const and thread-safe.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/rigid3d.h"
#include "synth/scene_layout.h"

namespace dnd {

// What a ray hit.
struct RayHit {
  bool hit = false;
  // Distance along the (normalised) ray direction, metres.
  double distance_m = 0.0;
  Eigen::Vector3d point_world = Eigen::Vector3d::Zero();
  // Unit geometric normal facing the ray origin.
  Eigen::Vector3d normal_world = Eigen::Vector3d::Zero();
  // Person instance id (PersonSpec::id), 0 for the static scene.
  int person_id = 0;
  // Index into layout().boxes for static hits, -1 otherwise.
  int box_index = -1;
  // Body part (PersonPart) for person hits, -1 otherwise.
  int part = -1;
  // Index into layout().people for person hits, -1 otherwise.
  int person_index = -1;
};

struct PixelRays;

// Options of SynthScene::Render().
struct RenderSettings {
  bool include_people = true;
  // Compute the colour image (shading and textures); off for depth / mask only.
  bool rgb = true;
  // Standard deviation of the colour noise in 8-bit steps (0 = noise-free).
  double rgb_noise_sigma = 1.2;
  // Seeds the colour noise; the generator passes a per-frame value.
  uint64_t noise_seed = 0;
  // Also fill RenderOutput::albedo_luma and ::glossy (for the Kinect model).
  bool surface_flags = false;
  // Worker threads (<= 0: hardware concurrency). Results never depend on it.
  int num_threads = 1;
};

// What SynthScene::Render() produces, all at the camera's size.
struct RenderOutput {
  RgbImage rgb;
  DepthMap depth;
  InstanceMask mask;
  // Albedo luminance in [0, 1] and 1 for glossy surfaces (when surface_flags).
  Image<float> albedo_luma;
  Image<uint8_t> glossy;
  // Cosine between the ray and the surface normal (when surface_flags).
  Image<float> incidence_cos;
};

// Ray casting of a scene layout.
class SynthScene {
 public:
  // Builds the static scene; people windows are built on first use.
  explicit SynthScene(SceneLayout layout);
  ~SynthScene();
  SynthScene(const SynthScene&) = delete;
  SynthScene& operator=(const SynthScene&) = delete;

  // Returns the layout the scene was built from.
  const SceneLayout& layout() const { return layout_; }

  // Casts a ray from `origin` along `direction` (any non-zero length) at `time_s`; people are
  // skipped when `static_only`. Returns the nearest hit closer than `max_distance_m`.
  RayHit CastRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double time_s,
                 bool static_only, double max_distance_m = 1e30) const;

  // Casts `count` rays, each with its own origin, direction and time (as CastRay, but traced
  // together: faster for LiDAR columns).
  void CastRays(const Eigen::Vector3d* origins, const Eigen::Vector3d* directions,
                const double* times_s, int count, bool static_only, double max_distance_m,
                RayHit* hits) const;

  // Returns the z-depth seen through `pixel` (COLMAP convention, sub-pixel allowed) of a
  // camera with pose cam_from_world at `time_s`, or 0 when the ray hits nothing (people as in
  // CastRay: exact at multiples of 0.1 s, within 1 cm in between).
  double DepthAtPixel(const Camera& camera, const Rigid3d& cam_from_world,
                      const Eigen::Vector2d& pixel, double time_s, bool static_only) const;

  // Renders a z-depth map through every pixel centre (0 = no hit).
  DepthMap RenderDepth(const Camera& camera, const Rigid3d& cam_from_world, double time_s,
                       bool include_people, int num_threads = 1) const;

  // Renders colour, depth and the instance mask of a camera at `time_s`.
  void Render(const Camera& camera, const Rigid3d& cam_from_world, double time_s,
              const RenderSettings& settings, RenderOutput* output) const;

  // Returns the shaded colour (linear RGB) of a hit seen along `direction` with a pixel
  // footprint of `footprint_m`; `albedo` (may be null) receives the surface albedo.
  Eigen::Vector3f Shade(const RayHit& hit, const Eigen::Vector3d& direction, double time_s,
                        double footprint_m, Eigen::Vector3f* albedo, bool* glossy) const;

  // Returns the indices into layout().people (ascending, no repeats) of the people the ray
  // passes through before it reaches the static scene. With only a subset S of the people in
  // the scene, the ray ends on a person exactly when one of these is in S: the generator
  // sizes its crowd with it from one pass over all candidates.
  std::vector<int> PeopleAlongRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  double time_s) const;

  // Frees the people geometry of time windows that end before `time_s` (memory bound for
  // long captures; they are rebuilt if needed again).
  void ReleaseWindowsBefore(double time_s) const;

  // Length of one people time window and its number of Embree time steps.
  static constexpr double kWindowSeconds = 0.1;
  static constexpr int kWindowTimeSteps = 2;

 private:
  struct Window;
  struct EmbreeState;
  std::shared_ptr<const Window> GetWindow(double time_s, int64_t* index) const;
  std::shared_ptr<const Window> GetSnapshot(double time_s) const;
  void BuildPeople(Window* window, int time_steps) const;
  RayHit Trace(const Window* window, float ray_time, const Eigen::Vector3d& origin,
               const Eigen::Vector3d& unit_direction, double max_distance_m) const;
  void TraceMany(const Window* window, const float* ray_times, bool shared_time,
                 const Eigen::Vector3d* origins, bool shared_origin,
                 const Eigen::Vector3d* unit_directions, int count, double max_distance_m,
                 RayHit* hits) const;

  std::shared_ptr<const PixelRays> RaysFor(const Camera& camera) const;

  SceneLayout layout_;
  std::unique_ptr<EmbreeState> embree_;
  std::vector<Eigen::Matrix3d> box_rotations_;
  // Box index and face (+x, -x, +y, -y, +z, -z) of every static triangle.
  std::vector<int> prim_box_;
  std::vector<uint8_t> prim_face_;
  mutable std::mutex windows_mutex_;
  mutable std::map<int64_t, std::shared_ptr<const Window>> windows_;
  mutable std::vector<std::shared_ptr<const Window>> snapshots_;
  mutable std::mutex rays_mutex_;
  mutable std::vector<std::pair<Camera, std::shared_ptr<const PixelRays>>> rays_cache_;
};

// Precomputed unit ray directions of every pixel centre of a camera (camera frame), with
// the distortion of the model inverted.
struct PixelRays {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3f> directions;

  // Computes the rays of `camera`.
  static PixelRays ForCamera(const Camera& camera);
};

}  // namespace dnd

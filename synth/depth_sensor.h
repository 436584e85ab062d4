// A Kinect v1-like depth camera on the synthetic rig, written as a kapture `depth` sensor.
//
// The depth camera ("depth0") sits 2.5 cm to the left of its colour camera (cam0's -x, as the
// IR camera of a Kinect v1 sits beside the RGB camera, with the IR projector 7.5 cm to its
// right), slightly rotated (about 0.8, 0.4 and 0.25 degrees about y, x and z). It is a
// PINHOLE camera of the colour camera's size with the Kinect's field of view
// (f = 580 px at 640 px width, scaled with the width). It runs at its own rate, unsynchronised
// with the colour cameras: frame j at first_frame_us + round(j * 1e6 / fps) microseconds.
// Each frame is the scene's exact z-depth at the frame's own time (people included), passed
// through the Kinect model of synth/kinect.h with the depth camera's own focal length (or
// written as it is with writes_exact, `dnd synth --depth-model exact`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/rigid3d.h"
#include "synth/kinect.h"
#include "synth/rig.h"
#include "synth/scene.h"

namespace dnd {

// One depth camera of the rig.
struct RigDepthSensor {
  // kapture sensor id ("depth0") and name.
  std::string id;
  std::string name;
  Camera camera;
  Rigid3d depth_from_rig;
  // Frame rate and the time of frame 0, microseconds after the capture's t = 0.
  double fps = 30.0;
  int64_t first_frame_us = 5000;
  // The measurement model (focal_px is the depth camera's own focal length).
  KinectOptions kinect;
  // Write the exact z-depth into records_depth instead of the Kinect measurement.
  bool writes_exact = false;
};

// Returns the depth camera mounted beside `colour` (see the header comment), at `fps`.
RigDepthSensor MakeKinectDepthSensor(const RigCamera& colour, double fps);

// Returns the frame times of `sensor` (microseconds after t = 0) up to and including end_us.
std::vector<int64_t> DepthFrameTimesUs(const RigDepthSensor& sensor, int64_t end_us);

// One frame of a depth sensor: the exact z-depth (0 = no hit) and the Kinect measurement
// (0 = no measurement), both at the sensor's size.
struct DepthSensorFrame {
  DepthMap exact;
  DepthMap measured;
};

// Ray-casts the exact z-depth of `camera` (at cam_from_world, `time_s`) with the surface flags
// the Kinect model needs and applies the model; `seed` seeds its noise and holes. `threads`
// never changes the result.
DepthSensorFrame RenderKinectFrame(const SynthScene& scene, const Camera& camera,
                                   const Rigid3d& cam_from_world, double time_s,
                                   const KinectOptions& kinect, uint64_t seed, int threads);

// Ray-casts `scene` from `sensor` at `time_s` (the rig at trajectory.WorldFromRig(time_s)) and
// applies the Kinect model; `seed` seeds its noise and holes. `threads` never changes the
// result.
DepthSensorFrame RenderDepthSensorFrame(const SynthScene& scene, const RigDepthSensor& sensor,
                                        const RigTrajectory& trajectory, double time_s,
                                        uint64_t seed, int threads);

}  // namespace dnd

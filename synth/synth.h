// `dnd synth`: synthetic crowded indoor captures written in the real raw formats (kapture
// 1.1 as a NAVER LABS release, TUM RGB-D), plus an oracle with exact depth and person masks.
//
// Output layout of GenerateCapture(options, DIR):
//   DIR/kapture/sensors/
//     sensors.txt          cam<k> (PINHOLE for cam0, OPENCV otherwise; COLMAP parameter
//                          order and pixel convention), lidar0 (vertical spin axis) and
//                          lidar1 (horizontal spin axis), type lidar; with --depth-sensor
//                          also depth0, kinect_v1_depth, depth, PINHOLE, w, h, fx, fy, cx, cy
//                          (kapture 1.1's depth sensor: a camera model for its depth maps)
//     rigs.txt             rig, sensor, qw qx qy qz tx ty tz = sensor_from_rig (every camera,
//                          LiDAR and, with --depth-sensor, depth0)
//     trajectories.txt     timestamp, rig, qw qx qy qz tx ty tz = rig_from_world, every
//                          10 ms (100 Hz) and at every image and depth frame time; between
//                          rows the rig moves
//                          exactly as centre-linear / rotation-slerp interpolation says
//     records_camera.txt   timestamp, cam<k>, cam<k>/<timestamp>.png
//     records_lidar.txt    timestamp, lidar<j>, lidar<j>/<timestamp>.pcd (timestamp = start of
//                          the 0.1 s sweep; PCD layout in synth/lidar.h)
//     records_depth.txt    (--depth-sensor only) timestamp, depth0, depth0/<timestamp>.depth
//                          for every frame of the depth camera (30 Hz by default, first frame
//                          5 ms after t = 0, until 30 ms after the last image; the camera and
//                          its mounting are described in synth/depth_sensor.h)
//     records_data/        the PNG images and PCD sweeps; with --depth-sensor also
//                          depth0/<timestamp>.depth: kapture depth maps, raw float32
//                          little-endian z-depth in metres, row-major, no header, at the size
//                          of depth0's camera in sensors.txt; 0 = no measurement (Kinect model
//                          of synth/kinect.h with depth0's focal length)
//   Timestamps are integer microseconds from kSynthTimeOriginUs (all cameras fire together).
//   DIR/tum/<preset>_cam<k>/   (format tum or both): rgb/<t>.png, depth/<t>.png (16-bit,
//     depth * 5000, Kinect model of synth/kinect.h, registered to rgb, timestamps 5..20 ms
//     after the rgb ones), rgb.txt, depth.txt ("timestamp filename"), groundtruth.txt
//     ("timestamp tx ty tz qx qy qz qw" = world_from_cam of the colour camera, quaternion
//     scalar last, at 100 Hz), calibration.json ({model, width, height, params} as the
//     `camera` of frames.jsonl, COLMAP convention, plus "depth_factor": 5000). <t> is
//     seconds with 6 decimals.
//   DIR/oracle/ (never inside the kapture or TUM trees):
//     kapture/masks/<image path relative to records_data>          16-bit PNG, 0 = background,
//                                                                  k = person instance k
//     kapture/depth/<image path, extension .tiff>                  float32 z-depth, metres
//                    (uncompressed TIFF written by core_io WriteDepth with a fixed time
//                    stamp; 0 = no hit)
//     kapture/depth_sensor/<depth path, extension .tiff>           (--depth-sensor) depth0's
//                    exact z-depth at the depth frame's own time, before the Kinect model
//                    (float32 TIFF as above; 0 = no hit), e.g. depth0/<timestamp>.tiff
//     tum/<seq>/masks/<rgb path relative to the sequence>          (e.g. rgb/<t>.png)
//     tum/<seq>/depth/<rgb path, extension .tiff>
//     people.jsonl   one line per image: timestamp_us, sensor_id, kapture_image,
//                    tum_sequence / tum_image (when written), person_pixel_share,
//                    num_people (people covering >= 0.1 % of the image), people [{id,
//                    pixels, bbox [x0, y0, x1, y1) px, position_world (floor point),
//                    velocity_world, distance_m (camera to body centre), height_m, walking,
//                    role}] for every person with at least one pixel
//     scene.json     world_up, units, preset, seed, time origin, boxes, people, rig, crowd;
//                    with --depth-sensor rig.depth_sensors [{id, camera, depth_from_rig, fps,
//                    first_frame_us, model ("kinect" | "exact"), kinect {focal_px, baseline_m, subpixel,
//                    disparity_noise_px, min_depth_m, max_depth_m}}]
//   DIR/scene.ply    the static scene and the people at t = 0 (binary PLY with colours)
//   provenance.json  in DIR, DIR/kapture, DIR/oracle and every TUM sequence
// Depth and masks are at the raw images' resolution and distortion. Files are byte-identical
// for a given seed and options, whatever the thread count (provenance.json excluded).
//
// Where it is done: PlanCapture in synth/capture_plan.cc; one writer per output,
// synth/kapture_capture_writer.h, synth/tum_capture_writer.h and synth/oracle_writer.h;
// GenerateCapture (synth.cc) renders the frames, sweeps and depth frames in time order.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "synth/depth_sensor.h"
#include "synth/rig.h"
#include "synth/scene_layout.h"

namespace dnd {

// Microseconds of the capture's t = 0 in the written timestamps (2020-09-13 12:26:40 UTC).
inline constexpr int64_t kSynthTimeOriginUs = 1600000000000000LL;

// Options of `dnd synth`.
struct SynthOptions {
  // metro | store.
  std::string preset = "metro";
  // kapture | tum | both.
  std::string format = "kapture";
  // Frames per camera.
  int frames = 120;
  int cameras = 2;
  int width = 640;
  int height = 480;
  double fps = 10.0;
  // Target share of person pixels in [0, 0.6]; negative: the preset's (metro 0.13, store 0.07).
  double crowd = -1.0;
  int64_t seed = 0;
  // Worker threads (0: all cores). Never changes the output.
  int threads = 0;
  // Write the LiDAR sweeps.
  bool lidar = true;
  // LiDAR range noise sigma in metres (0 = exact).
  double lidar_noise_m = 0.01;
  // Write a Kinect-like depth camera beside cam0 as a kapture records_depth sensor (kapture
  // format only), and its exact depth into the oracle.
  bool depth_sensor = false;
  // Frames per second of the depth camera.
  double depth_fps = 30.0;
  // What the depth camera writes into records_depth: "kinect" (the Kinect model) or "exact"
  // (the exact z-depth, which isolates the registration's own error from the sensor's).
  std::string depth_model = "kinect";
  // Write DIR/scene.ply.
  bool scene_ply = true;
  // Replace an existing output (its kapture/, tum/, oracle/ and scene files).
  bool overwrite = false;

  // Throws dnd::Error naming the option when a value is out of range.
  void Check() const;
};

// What GenerateCapture wrote.
struct SynthSummary {
  int64_t num_images = 0;
  int64_t num_tum_frames = 0;
  int64_t num_sweeps = 0;
  int64_t num_lidar_points = 0;
  int64_t num_depth_frames = 0;
  int num_people = 0;
  double target_person_share = 0.0;
  // Mean share of person pixels over all images, and mean people per image (covering at
  // least 0.1 % of it).
  double person_pixel_share = 0.0;
  double people_per_image = 0.0;
  double seconds = 0.0;
};

// Everything a capture is made of, before any file is written: the scene with its calibrated
// crowd (instance ids 1..N), the rig and its trajectory (knots every 10 ms from t = 0), and
// the image times. Tests of other libraries use it to rebuild the exact scene of a capture:
//   SynthCapturePlan plan = PlanCapture(options);  SynthScene scene(plan.layout);
// (MakePresetStaticLayout(preset, seed) alone gives its static part.)
struct SynthCapturePlan {
  SceneLayout layout;
  SynthRig rig;
  // Depth cameras (with SynthOptions::depth_sensor) and their frame times, microseconds
  // after kSynthTimeOriginUs.
  std::vector<RigDepthSensor> depth_sensors;
  std::vector<std::vector<int64_t>> depth_frame_us;
  RigTrajectory trajectory;
  // Image times in microseconds after kSynthTimeOriginUs, per frame (all cameras together).
  std::vector<int64_t> frame_us;
  // LiDAR sweeps (each 0.1 s, starting at multiples of 0.1 s) and the trajectory's end.
  int64_t num_sweeps = 0;
  int64_t end_us = 0;
  double target_person_share = 0.0;
  // Person-pixel share of the chosen crowd on the calibration previews.
  double preview_person_share = 0.0;
  int num_candidates = 0;
};

// Builds the plan of a capture (deterministic for the options; the thread count never
// matters). Throws dnd::Error for invalid options.
SynthCapturePlan PlanCapture(const SynthOptions& options);

// Generates a capture into `out_dir` (see the layout above).
SynthSummary GenerateCapture(const SynthOptions& options, const std::filesystem::path& out_dir);

// Returns the oracle depth path for an image path: the same path with extension ".tiff".
std::string OracleDepthPath(const std::string& image_path);

// Returns the TUM sequence name of camera `camera_index` of a preset ("metro_cam0").
std::string TumSequenceName(const std::string& preset, int camera_index);

}  // namespace dnd

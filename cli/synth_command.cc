#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "synth/synth.h"
#include "util/file_util.h"
#include "util/option_parser.h"
#include "util/progress.h"

namespace dnd {

int RunSynthCommand(const CommandArgs& args) {
  SynthOptions options;
  std::string out_dir;
  bool no_lidar = false, no_ply = false, quiet = false;
  int64_t seed = 0;
  OptionParser parser(
      "dnd synth --preset metro|store --out DIR [--format kapture|tum|both] [--frames N] "
      "[--cameras K] [--width W --height H] [--fps F] [--crowd SHARE] [--seed S] "
      "[--depth-sensor [--depth-fps F] [--depth-model kinect|exact]]",
      "Generate a synthetic crowded indoor capture: kapture (cameras + 2 LiDARs, as a NAVER "
      "LABS release) and/or TUM RGB-D sequences, with an oracle of exact depth and person masks.");
  parser.AddChoice("preset", &options.preset, {"metro", "store"},
                   "Scene: metro (concourse) or store (department store).");
  parser.AddString("out", &out_dir, "Output folder (gets kapture/, tum/, oracle/, scene.ply).",
                   true);
  parser.AddChoice("format", &options.format, {"kapture", "tum", "both"}, "Output formats.");
  parser.AddInt("frames", &options.frames, "Frames per camera.");
  parser.AddInt("cameras", &options.cameras, "Cameras on the rig.");
  parser.AddInt("width", &options.width, "Image width in pixels.");
  parser.AddInt("height", &options.height, "Image height in pixels.");
  parser.AddDouble("fps", &options.fps, "Camera frames per second.");
  parser.AddDouble("crowd", &options.crowd,
                   "Target share of person pixels; -1: the preset's (metro 0.13, store 0.07).");
  parser.AddInt("seed", &seed, "Random seed; the same seed gives byte-identical files.");
  parser.AddInt("threads", &options.threads,
                "Worker threads; 0: all cores. Never changes the output.");
  parser.AddDouble("lidar-noise", &options.lidar_noise_m,
                   "LiDAR range noise sigma in metres (0 = exact).");
  parser.AddFlag("no-lidar", &no_lidar, "Do not write LiDAR sweeps.");
  parser.AddFlag("depth-sensor", &options.depth_sensor,
                 "Also write a Kinect-like depth camera beside cam0 (kapture records_depth, "
                 "sensor depth0) and its exact depth into the oracle.");
  parser.AddDouble("depth-fps", &options.depth_fps, "Depth camera frames per second.");
  parser.AddChoice("depth-model", &options.depth_model, {"kinect", "exact"},
                   "What the depth camera writes: the Kinect model's measurement, or the exact "
                   "z-depth (to score the registration apart from the sensor's noise).");
  parser.AddFlag("no-ply", &no_ply, "Do not write scene.ply.");
  parser.AddFlag("overwrite", &options.overwrite,
                 "Replace the outputs of an earlier run in --out.");
  parser.AddFlag("quiet", &quiet, "No progress display.");
  if (!parser.Parse(args)) return 0;
  options.seed = seed;
  options.lidar = !no_lidar;
  options.scene_ply = !no_ply;
  if (quiet) Progress::SetQuiet(true);
  const SynthSummary summary = GenerateCapture(options, out_dir);
  std::printf(
      "%s: %lld images, %lld TUM frames, %lld LiDAR sweeps (%lld points), %lld depth frames, "
      "%d people; "
      "person pixels %.4f (target %.4f), %.2f people per image; %.1f s\n",
      out_dir.c_str(), static_cast<long long>(summary.num_images),
      static_cast<long long>(summary.num_tum_frames), static_cast<long long>(summary.num_sweeps),
      static_cast<long long>(summary.num_lidar_points),
      static_cast<long long>(summary.num_depth_frames), summary.num_people,
      summary.person_pixel_share, summary.target_person_share, summary.people_per_image,
      summary.seconds);
  if (options.format != "tum") {
    // The capture's world up and mask source are facts of the generator that kapture cannot
    // carry: the ingest takes them as flags.
    const nlohmann::json scene = nlohmann::json::parse(
        ReadFileToString(std::filesystem::path(out_dir) / "oracle" / "scene.json"));
    const nlohmann::json& up = scene.at("world_up");
    std::printf("ingest it with: dnd ingest kapture --input %s/kapture --masks "
                "%s/oracle/kapture/masks --mask-source oracle --world-up %g,%g,%g --out SPLIT\n",
                out_dir.c_str(), out_dir.c_str(), up[0].get<double>(), up[1].get<double>(),
                up[2].get<double>());
  }
  return 0;
}

}  // namespace dnd

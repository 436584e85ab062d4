// The oracle of `dnd synth` beyond the per-image depth and masks: people.jsonl (who is seen
// in every image) and scene.json (the scene, crowd and rig), as laid out in synth/synth.h.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/rigid3d.h"
#include "synth/kinect.h"
#include "synth/synth.h"

namespace dnd {

// Which image a people.jsonl line describes; an empty kapture_image or tum_image leaves that
// field out.
struct OracleImageRef {
  int64_t timestamp_us = 0;
  std::string sensor_id;
  std::string kapture_image;
  std::string tum_sequence;
  std::string tum_image;
};

// One image's line of people.jsonl and its person statistics.
struct OraclePeopleRecord {
  // The JSON line, newline included.
  std::string line;
  // Share of person pixels, and people covering at least 0.1 % of the image.
  double person_pixel_share = 0.0;
  int num_people = 0;
};

// Returns the people.jsonl record of an image with instance mask `mask`, taken at `time_s`
// by a camera at cam_from_world, of a scene with `layout`'s people.
OraclePeopleRecord MakeOraclePeopleRecord(const SceneLayout& layout, const OracleImageRef& image,
                                          const Rigid3d& cam_from_world, double time_s,
                                          const InstanceMask& mask);

// Returns scene.json of a capture; `tum_kinect` (null without TUM output) adds its "kinect".
nlohmann::json OracleSceneJson(const SynthOptions& options, const SynthCapturePlan& plan,
                               const SynthSummary& summary, const KinectOptions* tum_kinect);

}  // namespace dnd

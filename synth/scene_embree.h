// Private to SynthScene's implementation (synth/scene*.cc): the Embree objects behind the
// scene and the face order of its boxes.
#pragma once

#include <embree3/rtcore.h>

#include "synth/scene.h"
#include "util/error.h"

namespace dnd {

// Face order of a box: +x, -x, +y, -y, +z, -z; the axis and the sign of each face's normal.
inline constexpr int kBoxFaceAxis[6] = {0, 0, 1, 1, 2, 2};
inline constexpr double kBoxFaceSign[6] = {1, -1, 1, -1, 1, -1};

// Throws dnd::Error naming `what` when the Embree device has recorded an error.
inline void CheckEmbreeDevice(RTCDevice device, const char* what) {
  const RTCError error = rtcGetDeviceError(device);
  Check(error == RTC_ERROR_NONE, "synth: Embree failed while ", what, " (error code ",
        static_cast<int>(error), ")");
}

// The Embree device and the static scene (boxes); the scene is released before the device.
struct SynthScene::EmbreeState {
  RTCDevice device = nullptr;
  RTCScene static_scene = nullptr;
  ~EmbreeState() {
    if (static_scene != nullptr) rtcReleaseScene(static_scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }
};

// The people of one time window (or a snapshot at one time) as an Embree scene.
struct SynthScene::Window {
  RTCScene scene = nullptr;
  double start_s = 0.0;
  ~Window() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }
};

}  // namespace dnd

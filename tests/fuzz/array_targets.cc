// Fuzz targets of the array and image readers: binary PCD (ingest/kapture/lidar_ground_truth.h),
// .npy (util/npy.h, core_io/depth_io.h), kapture .depth, Middlebury .flo
// (ingest/pack/flo_io.h), NYU raw depth PGMs (ingest/nyu/nyu_raw.h) and greyscale PNGs
// (core_io/png_gray.h, with the libpng fallback behind ReadInstanceMask and png16 ReadDepth).
#include <cstdint>
#include <string>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "core_io/png_gray.h"
#include "ingest/kapture/lidar_ground_truth.h"
#include "ingest/nyu/nyu_raw.h"
#include "ingest/pack/flo_io.h"
#include "tests/fuzz/fuzz_targets.h"
#include "util/error.h"
#include "util/npy.h"

namespace dnd::fuzz {
namespace {

std::string AsString(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace

int FuzzPcd(const uint8_t* data, size_t size) {
  const auto path = FreshFuzzDir() / "sweep.pcd";
  WriteFuzzFile(path, AsString(data, size));
  try {
    (void)ReadPcdSweep(path);
  } catch (const Error&) {
  }
  return 0;
}

int FuzzNpy(const uint8_t* data, size_t size) {
  const std::string bytes = AsString(data, size);
  try {
    (void)ParseNpy(bytes, "fuzz.npy");
  } catch (const Error&) {
  }
  const auto path = FreshFuzzDir() / "depth.npy";
  WriteFuzzFile(path, bytes);
  try {
    (void)ReadDepth(path, DepthEncoding{"npy", 1000.0});
  } catch (const Error&) {
  }
  try {
    (void)ReadDepthStack(path, 1000.0);
  } catch (const Error&) {
  }
  return 0;
}

int FuzzPngGray(const uint8_t* data, size_t size) {
  InstanceMask image;
  int bit_depth = 0;
  (void)DecodeGrayPng(data, size, &image, &bit_depth);
  const auto path = FreshFuzzDir() / "mask.png";
  WriteFuzzFile(path, AsString(data, size));
  try {
    (void)ReadInstanceMask(path);
  } catch (const Error&) {
  }
  try {
    (void)ReadDepth(path, DepthEncoding{"png16", 5000.0});
  } catch (const Error&) {
  }
  return 0;
}

int FuzzKaptureDepth(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  const int width = data[0] | (data[1] << 8);
  const int height = data[2] | (data[3] << 8);
  const auto path = FreshFuzzDir() / "frame.depth";
  WriteFuzzFile(path, AsString(data + 4, size - 4));
  try {
    (void)ReadDepth(path, DepthEncoding{"kapture_depth", 0.0}, width, height);
  } catch (const Error&) {
  }
  return 0;
}

int FuzzFlo(const uint8_t* data, size_t size) {
  const auto path = FreshFuzzDir() / "flow.flo";
  WriteFuzzFile(path, AsString(data, size));
  try {
    (void)ReadFlo(path);
  } catch (const Error&) {
  }
  return 0;
}

int FuzzPgm(const uint8_t* data, size_t size) {
  const auto path = FreshFuzzDir() / "d-1294439283.377657-2381571548.pgm";
  WriteFuzzFile(path, AsString(data, size));
  for (bool little_endian : {true, false}) {
    try {
      (void)ReadPgm16(path, little_endian);
    } catch (const Error&) {
    }
  }
  try {
    (void)ReadNyuRawDepth(path);
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace dnd::fuzz

// Depth map I/O in every format a split may use.
//
// Formats (DepthEncoding::format):
//   tiff           32-bit float, 1 channel, uncompressed (OpenImageIO); the default write format
//   exr            32-bit float, 1 channel, zip-compressed (OpenImageIO)
//   png16          16-bit unsigned PNG, depth_m = value / scale (scale 1000, 5000 or 256);
//                  0 = no value; on write, depths that do not fit in 16 bits are written as 0
//   npy            NumPy float32, float16, or uint16 (depth_m = value / scale), shape (H, W)
//   kapture_depth  raw float32 little-endian, row-major, no header: size from the camera
// All readers return z-depth in metres with 0 = no value, and throw dnd::Error naming the file
// for a missing, truncated, 0-byte or wrong-size file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/split.h"

namespace dnd {

// Returns the default encoding for written depth maps (uncompressed float32 TIFF; see
// datasets.md for the measurement behind the choice).
DepthEncoding DefaultDepthEncoding();

// Returns the file extension (with dot) of a format: ".tiff", ".exr", ".png", ".npy", ".depth".
std::string DepthFormatExtension(const std::string& format);

// Infers the format from a path's extension; throws dnd::Error for unknown extensions.
std::string DepthFormatFromPath(const std::filesystem::path& path);

// Reads a depth map. `encoding.format` may be "auto" (from the extension). `width` and `height`
// are needed for kapture_depth and, when > 0, are checked for every format.
DepthMap ReadDepth(const std::filesystem::path& path, const DepthEncoding& encoding, int width = 0,
                   int height = 0);

// ReadDepth() into `*depth`, reusing the buffer it holds for float32 TIFFs (a loop over maps of
// one size then allocates nothing); `*depth` is unspecified after a throw.
void ReadDepthInto(const std::filesystem::path& path, const DepthEncoding& encoding, int width,
                   int height, DepthMap* depth);

// Writes a depth map atomically in `encoding`.
void WriteDepth(const std::filesystem::path& path, const DepthMap& depth,
                const DepthEncoding& encoding);

// Reads a stack of depth maps from one .npy of shape (N, H, W) (float32, float16 or uint16
// with `scale`).
std::vector<DepthMap> ReadDepthStack(const std::filesystem::path& path, double scale = 0.0);

// Writes a stack of equally sized depth maps as one float32 .npy of shape (N, H, W).
void WriteDepthStack(const std::filesystem::path& path, const std::vector<DepthMap>& depths);

}  // namespace dnd

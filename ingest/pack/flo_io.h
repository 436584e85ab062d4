// Middlebury .flo optical-flow files: the flow format of the Middlebury benchmark, written by
// FlowNet2, PWC-Net, RAFT and most flow tools; read by `dnd pack --flow-dir` to import the flow
// of another method instead of computing DIS. Needs no OpenCV.
//
// A .flo file, all fields little-endian:
//   bytes 0-3    float32 202021.25, the tag (the ASCII bytes "PIEH")
//   bytes 4-7    int32 width in pixels (> 0)
//   bytes 8-11   int32 height in pixels (> 0)
//   bytes 12-    width * height * 2 float32, row major (row 0 first), interleaved (u, v) per
//                pixel: the displacement in pixels along x (columns, to the right) and y (rows,
//                down), so that pixel p of the first image matches p + (u, v) in the second
// The file is exactly 12 + 8 * width * height bytes. Middlebury marks unknown flow with values
// whose magnitude exceeds 1e9 (kFloUnknownThreshold); the reader returns them unchanged.
#pragma once

#include <filesystem>
#include <vector>

namespace dnd {

// The .flo tag: 202021.25 as float32 ("PIEH").
inline constexpr float kFloTag = 202021.25f;

// Flow components with a magnitude above this (or not finite) are unknown (Middlebury's
// UNKNOWN_FLOW_THRESH).
inline constexpr float kFloUnknownThreshold = 1e9f;

// A dense flow field in pixels.
struct FlowField {
  int width = 0;
  int height = 0;
  // 2 * width * height floats: u, v of pixel (x, y) at 2 * (y * width + x) and the next index.
  std::vector<float> uv;

  // Returns the x displacement of pixel (x, y).
  float u(int x, int y) const { return uv[2 * (static_cast<size_t>(y) * width + x)]; }
  // Returns the y displacement of pixel (x, y).
  float v(int x, int y) const { return uv[2 * (static_cast<size_t>(y) * width + x) + 1]; }
};

// Reads a .flo file. Throws dnd::Error naming the file when it is missing, has a wrong tag, a
// non-positive or implausible size (above 100000 pixels a side), or is truncated or too long.
FlowField ReadFlo(const std::filesystem::path& path);

// Writes a .flo file atomically (temporary name, then rename). Throws dnd::Error naming the
// file when `flow` is inconsistent (uv.size() != 2 * width * height) or cannot be written.
void WriteFlo(const std::filesystem::path& path, const FlowField& flow);

}  // namespace dnd

// A fast path for the PNGs the suite writes most: non-interlaced 8- or 16-bit greyscale
// (instance masks, png16 depth). libdeflate inflates the whole image data at once and the rows
// are unfiltered in place; OpenCV's libpng path is the fallback for everything else.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/image.h"

namespace dnd {

// Decodes the PNG file held in `bytes` (`size` bytes) into `*out` as 16-bit values (8-bit
// samples are widened, as OpenCV's conversion does), reusing the buffer `out` already holds,
// and returns true. Returns false, leaving `*out` alone, for every file it does not decode
// itself: other colour types, bit depths or interlacing, chunks other than IHDR, IDAT, IEND and
// text/time/pHYs, a bad CRC, or image data that does not inflate to exactly the image's size;
// the caller then decodes with libpng, which either succeeds or reports the damage. When it
// returns true and `bit_depth` is not null, `*bit_depth` gets the file's (8 or 16).
bool DecodeGrayPng(const uint8_t* bytes, size_t size, InstanceMask* out,
                   int* bit_depth = nullptr);

// Returns how many images DecodeGrayPng() decoded itself since the process started (for tests).
int64_t GrayPngFastDecodes();

}  // namespace dnd

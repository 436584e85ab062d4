// Reading single-channel float32 TIFF depth maps with libtiff directly (no OpenImageIO
// round trip): the strips are decoded straight into the depth map's buffer.
#pragma once

#include <filesystem>

#include "core/image.h"

namespace dnd {

// Reads `path` into `*depth` when it is a stripped, single-channel, 32-bit IEEE float TIFF (any
// compression libtiff decodes), reusing the buffer `*depth` holds, and returns true; returns
// false, leaving `*depth` alone, for any other TIFF layout (the caller reads those another
// way). Throws dnd::Error naming the file when it is not a TIFF at all or its strips cannot be
// read (truncated or corrupt; `*depth` is then unspecified).
bool ReadFloatTiff(const std::filesystem::path& path, DepthMap* depth);

}  // namespace dnd

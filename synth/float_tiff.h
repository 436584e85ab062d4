// Byte-reproducible float32 TIFF encoding for the oracle's depth maps.
#pragma once

#include <string>

#include "core/image.h"

namespace dnd {

// Returns an uncompressed little-endian float32 TIFF of `depth` (baseline tags only, one
// strip). Unlike the OpenImageIO writer it stores no DateTime, so equal depth maps give
// byte-identical files; ReadDepth reads it back.
std::string EncodeFloatTiff(const DepthMap& depth);

}  // namespace dnd

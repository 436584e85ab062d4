// The synthetic scene as a mesh for viewers (DIR/scene.ply of `dnd synth`).
#pragma once

#include <string>

#include "synth/scene_layout.h"

namespace dnd {

// Returns a binary little-endian PLY of the static boxes and the people at t = 0: vertices
// (float x, y, z in world metres; uchar red, green, blue) and triangle faces.
std::string ScenePly(const SceneLayout& layout);

}  // namespace dnd

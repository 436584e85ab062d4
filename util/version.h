// Version of the dnd suite and of the source tree it was built from.
#pragma once

#include <string>

namespace dnd {

// Returns the suite's version, e.g. "0.1.0".
std::string DndVersion();

// Returns the git commit the binary was built from ("unknown" outside a git checkout).
std::string DndGitHash();

}  // namespace dnd

#include "util/version.h"

#ifndef DND_VERSION_STRING
#define DND_VERSION_STRING "0.0.0"
#endif
#ifndef DND_GIT_HASH_STRING
#define DND_GIT_HASH_STRING "unknown"
#endif

namespace dnd {

std::string DndVersion() { return DND_VERSION_STRING; }

std::string DndGitHash() { return DND_GIT_HASH_STRING; }

}  // namespace dnd

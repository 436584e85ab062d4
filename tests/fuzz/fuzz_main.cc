// The libFuzzer entry point of one target, chosen at compile time by DND_FUZZ_TARGET.
#include <cstdio>
#include <cstdlib>

#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const dnd::fuzz::FuzzTarget* target = dnd::fuzz::FindFuzzTarget(DND_FUZZ_TARGET);
  if (target == nullptr) {
    std::fprintf(stderr, "error: no fuzz target named %s\n", DND_FUZZ_TARGET);
    std::abort();
  }
  return target->run(data, size);
}

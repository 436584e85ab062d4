// Fuzz targets of the JSON readers: pred.json with its prediction folder or stack
// (metrics/prediction.h), split.json + frames.jsonl (core/split.h) and the training pack's
// manifest.json (pack/pack_format.h).
#include <cstdint>
#include <string>
#include <vector>

#include "core/split.h"
#include "metrics/prediction.h"
#include "pack/pack_format.h"
#include "tests/fuzz/fuzz_targets.h"
#include "util/error.h"

namespace dnd::fuzz {

int FuzzPredJson(const uint8_t* data, size_t size) {
  const std::vector<std::string> sections = SplitFuzzSections(data, size, 2);
  const auto dir = FreshFuzzDir();
  WriteFuzzFile(dir / "pred.json", sections[0]);
  std::filesystem::path open = dir;
  if (!sections[1].empty()) {
    open = dir / "stack.npy";
    WriteFuzzFile(open, sections[1]);
  } else {
    // A folder prediction: one small float32 .npy for id f0.
    static const std::string f0 = [] {
      NpyArray array = MakeNpyArray(NpyDtype::kFloat32, {3, 4});
      for (size_t i = 0; i < 12; ++i) reinterpret_cast<float*>(array.data.data())[i] = 1.5f;
      return SerializeNpy(array);
    }();
    WriteFuzzFile(dir / "f0.npy", f0);
  }
  try {
    const PredictionSource source = PredictionSource::Open(open);
    for (const std::string& id : source.Ids()) {
      try {
        (void)source.Load(id, 4, 3);
      } catch (const Error&) {
      }
    }
  } catch (const Error&) {
  }
  return 0;
}

int FuzzSplit(const uint8_t* data, size_t size) {
  const std::vector<std::string> sections = SplitFuzzSections(data, size, 2);
  const auto dir = FreshFuzzDir();
  WriteFuzzFile(dir / "split.json", sections[0]);
  WriteFuzzFile(dir / "frames.jsonl", sections[1]);
  try {
    const Split split = ReadSplit(dir);
    for (size_t i = 0; i < split.frames.size(); ++i) {
      (void)split.Neighbors(i);
      (void)split.FindFrame(split.frames[i].id);
    }
  } catch (const Error&) {
  }
  return 0;
}

int FuzzPackManifest(const uint8_t* data, size_t size) {
  try {
    (void)PackManifestFromJson(std::string(reinterpret_cast<const char*>(data), size),
                               "manifest.json");
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace dnd::fuzz

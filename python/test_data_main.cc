// Writes the data of the Python module's tests: OUT/split (a synthetic split of N test frames,
// the third without a mask, and 1 train frame, default 4 of 64x48) and OUT/pred (noisy float
// TIFF predictions of every frame with pred.json, method "noisy").
//   dnd_python_test_data OUT_DIR [N WIDTH HEIGHT]
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "core_io/depth_io.h"
#include "metrics/prediction.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/file_util.h"

int main(int argc, char** argv) {
  if (argc != 2 && argc != 5) {
    std::fprintf(stderr, "usage: dnd_python_test_data OUT_DIR [N WIDTH HEIGHT]\n");
    return 2;
  }
  const int num_test = argc == 5 ? std::atoi(argv[2]) : 4;
  const int width = argc == 5 ? std::atoi(argv[3]) : 64;
  const int height = argc == 5 ? std::atoi(argv[4]) : 48;
  if (num_test < 1 || width < 8 || height < 8) {
    std::fprintf(stderr, "error: N must be >= 1, WIDTH and HEIGHT >= 8\n");
    return 2;
  }
  try {
    const std::filesystem::path out = argv[1];
    std::vector<dnd::SyntheticSplitFrame> frames;
    for (int i = 0; i <= num_test; ++i) {
      const dnd::SyntheticEvalImage image =
          dnd::MakeSyntheticEvalImage(width, height, 3, 0.05, 100 + i);
      dnd::SyntheticSplitFrame frame;
      frame.id = "f" + std::to_string(i);
      frame.partition = i == num_test ? dnd::Partition::kTrain : dnd::Partition::kTest;
      frame.gt = image.gt;
      if (i != 2) frame.mask = image.mask;
      frame.rgb = image.rgb;
      frames.push_back(frame);
    }
    dnd::WriteSyntheticSplit(out / "split", frames, {0.1, 10.0});
    dnd::CreateDirectories(out / "pred");
    for (size_t i = 0; i < frames.size(); ++i) {
      const dnd::DepthMap pred = dnd::MakeNoisyPrediction(frames[i].gt, 0.1, 7 + i);
      dnd::WriteDepth(out / "pred" / (frames[i].id + ".tiff"), pred, dnd::DefaultDepthEncoding());
    }
    dnd::PredictionInfo info;
    info.method = "noisy";
    dnd::WritePredictionInfo(out / "pred", info);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 1;
  }
  return 0;
}

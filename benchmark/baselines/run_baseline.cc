#include "benchmark/baselines/run_baseline.h"

#include <chrono>

#include "benchmark/baselines/completion.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "metrics/prediction.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/parallel_for.h"
#include "util/progress.h"
#include "util/provenance.h"

namespace dnd {

namespace fs = std::filesystem;

void BaselineRunOptions::Check() const {
  FindBaselineMethod(method);
  dnd::Check(!split_dir.empty(), "--split is required");
  dnd::Check(!out_dir.empty(), "--out is required");
  dnd::Check(partition == "test" || partition == "train" || partition == "all",
             "--partition must be test, train or all, got '", partition, "'");
  dnd::Check(threads >= 0, "--threads must be >= 0, got ", threads);
}

BaselineRunSummary RunBaselineOnSplit(const BaselineRunOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const BaselineMethod& method = FindBaselineMethod(options.method);
  const Split split = ReadSplit(options.split_dir);
  DepthEncoding sparse_encoding;
  sparse_encoding.format = "auto";
  const std::string encoding_key =
      options.sparse_variant.empty() ? std::string("sparse") : options.sparse_variant;
  if (auto it = split.info.encodings.find(encoding_key); it != split.info.encodings.end()) {
    sparse_encoding = it->second;
  }
  if (!options.sparse_variant.empty() &&
      !split.info.sparse_variants.count(options.sparse_variant)) {
    Fail(options.split_dir.string(), ": split.json has no sparse variant '", options.sparse_variant,
         "'");
  }
  std::vector<const FrameRecord*> frames;
  for (const FrameRecord& frame : split.frames) {
    if (frame.partition == Partition::kContext) continue;
    if (options.partition != "all" && PartitionName(frame.partition) != options.partition) continue;
    frames.push_back(&frame);
  }
  Check(!frames.empty(), options.split_dir.string(), ": no frame in partition '", options.partition,
        "'");
  CreateDirectories(options.out_dir);
  const DepthEncoding out_encoding = DefaultDepthEncoding();
  const std::string ext = DepthFormatExtension(out_encoding.format);

  BaselineRunSummary summary;
  summary.frames = static_cast<int64_t>(frames.size());
  std::vector<int> status(frames.size(), 0);  // 0 written, 1 no sparse file, 2 empty
  Progress progress("baseline " + options.method, summary.frames);
  ParallelFor(frames.size(), options.threads, [&](size_t k) {
    const FrameRecord& frame = *frames[k];
    std::string sparse_path = frame.sparse;
    if (!options.sparse_variant.empty()) {
      auto it = frame.sparse_variants.find(options.sparse_variant);
      sparse_path = it == frame.sparse_variants.end() ? "" : it->second;
    }
    if (sparse_path.empty()) {
      status[k] = 1;
    } else {
      const DepthMap sparse = ReadDepth(split.Resolve(sparse_path), sparse_encoding,
                                        frame.camera.width, frame.camera.height);
      if (CountValidDepth(sparse) == 0) {
        status[k] = 2;
      } else {
        RgbImage rgb;
        if (method.needs_rgb) rgb = ReadRgb(split.Resolve(frame.rgb));
        const DepthMap dense = method.run(sparse, method.needs_rgb ? &rgb : nullptr);
        WriteDepth(options.out_dir / (frame.id + ext), dense, out_encoding);
      }
    }
    progress.Advance();
  });
  progress.Finish();
  for (size_t k = 0; k < frames.size(); ++k) {
    if (status[k] == 0) ++summary.written;
    if (status[k] == 1) ++summary.no_sparse;
    if (status[k] == 2) ++summary.empty_sparse;
    if (status[k] != 0) summary.skipped_ids.push_back(frames[k]->id);
  }

  PredictionInfo info;
  info.kind = PredictionKind::kMetricDepth;
  info.format = out_encoding.format;
  info.method = options.method;
  info.split_hash = SplitHash(options.split_dir);
  WritePredictionInfo(options.out_dir, info);
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options["method"] = options.method;
  provenance.options["partition"] = options.partition;
  provenance.options["sparse_variant"] = options.sparse_variant;
  provenance.AddInputHash("split", options.split_dir.string(), info.split_hash);
  if (summary.no_sparse + summary.empty_sparse > 0) {
    provenance.notes.push_back(StrCat(summary.no_sparse, " frames without sparse file and ",
                                      summary.empty_sparse,
                                      " with an empty sparse map got no prediction"));
  }
  provenance.WriteToDirectory(options.out_dir);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace dnd

#include "benchmark/numpy_side_by_side.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstring>
#include <limits>

#include "benchmark/child_process.h"
#include "core_io/depth_io.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/npy.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

fs::path DefaultNumpyScript() {
  return fs::path(DND_SOURCE_DIR) / "benchmark" / "numpy_metrics.py";
}

bool HasNumpy(const std::string& python) {
  return RunChildProcess({python, "-c", "import numpy"}, "/dev/null").exit_code == 0;
}

NumpyMetricsRun RunNumpyMetrics(const std::string& python, const fs::path& script,
                                const fs::path& work_dir, const std::vector<DepthMap>& gt,
                                const std::vector<DepthMap>& pred,
                                const std::vector<InstanceMask>& mask, double min_m, double max_m,
                                bool clip, int repeat) {
  Check(!gt.empty() && gt.size() == pred.size() && gt.size() == mask.size(),
        "RunNumpyMetrics: need equally many ground-truth, prediction and mask images");
  CreateDirectories(work_dir);
  WriteDepthStack(work_dir / "gt.npy", gt);
  WriteDepthStack(work_dir / "pred.npy", pred);
  const int w = mask[0].width, h = mask[0].height;
  NpyArray masks = MakeNpyArray(NpyDtype::kUint16, {static_cast<int64_t>(mask.size()), h, w});
  for (size_t i = 0; i < mask.size(); ++i) {
    Check(mask[i].width == w && mask[i].height == h, "RunNumpyMetrics: masks differ in size");
    std::memcpy(masks.MutableAs<uint16_t>() + i * w * h, mask[i].data.data(),
                static_cast<size_t>(w) * h * 2);
  }
  WriteNpy(work_dir / "mask.npy", masks);
  const fs::path out = work_dir / "numpy.json";
  fs::remove(out);
  auto number = [](double value) {
    char text[64];
    std::snprintf(text, sizeof(text), "%.17g", value);
    return std::string(text);
  };
  std::vector<std::string> argv = {python, script.string(), "--gt", (work_dir / "gt.npy").string(),
                                   "--pred", (work_dir / "pred.npy").string(), "--mask",
                                   (work_dir / "mask.npy").string(), "--min", number(min_m),
                                   "--max", number(max_m)};
  if (clip) argv.push_back("--clip");
  for (const std::string& a : {std::string("--repeat"), std::to_string(repeat), std::string("--out"),
                               out.string()}) {
    argv.push_back(a);
  }
  const fs::path log = work_dir / "numpy.log";
  WriteFileAtomic(log, "$ " + Join(argv, " ") + "\n");
  // An argument vector, never a shell: paths with spaces, quotes or $() reach Python intact.
  const int status = RunChildProcess(argv, log).exit_code;
  if (status != 0) {
    Fail("numpy side-by-side failed (exit status ", status, "; command and output: ",
         log.string(), ")");
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFileToString(out));
  } catch (const nlohmann::json::exception& e) {
    Fail(out.string(), ": not valid JSON: ", e.what());
  }
  NumpyMetricsRun run;
  run.seconds = j.at("seconds").get<double>();
  run.mpixel_per_s = j.at("mpixel_per_s").get<double>();
  run.numpy_version = j.at("numpy").get<std::string>();
  const char* regions[3] = {"FB", "F", "B"};
  for (int r = 0; r < 3; ++r) {
    for (const nlohmann::json& image : j.at("metrics").at(regions[r])) {
      std::vector<double> values;
      for (const nlohmann::json& v : image) {
        values.push_back(v.is_null() ? std::numeric_limits<double>::quiet_NaN() : v.get<double>());
      }
      run.metrics[r].push_back(values);
    }
  }
  return run;
}

}  // namespace dnd

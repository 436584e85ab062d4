#include "ingest/kapture/kapture_time_share.h"

#include <algorithm>
#include <vector>

#include "ingest/kapture/kapture_reader.h"
#include "util/error.h"

namespace dnd {

std::pair<int64_t, int64_t> LastShareOfImageTimes(const std::filesystem::path& kapture_dir,
                                                  double share) {
  if (!(share > 0.0 && share < 1.0)) {
    Fail(kapture_dir.string(), ": the test share must be in (0, 1), got ", share);
  }
  std::vector<int64_t> times;
  for (const KaptureRecord& record : ReadKapture(kapture_dir).records_camera) {
    times.push_back(record.timestamp);
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  if (times.size() < 2) Fail(kapture_dir.string(), ": fewer than two image times");
  const size_t first = std::min(
      times.size() - 1, static_cast<size_t>((1.0 - share) * static_cast<double>(times.size())));
  return {times[first], times.back()};
}

std::set<int64_t> EveryNthImageTime(std::vector<int64_t> times, int n) {
  if (n < 2) Fail("every n-th image time: n must be >= 2, got ", n);
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  std::set<int64_t> chosen;
  for (size_t k = 0; k < times.size(); ++k) {
    if (static_cast<int>(k % n) == n / 2) chosen.insert(times[k]);
  }
  return chosen;
}

}  // namespace dnd

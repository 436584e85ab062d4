// Fuzz targets of the kapture text readers (ingest/kapture/kapture_reader.h).
#include <cstdint>
#include <string>
#include <vector>

#include "ingest/kapture/kapture_reader.h"
#include "tests/fuzz/fuzz_targets.h"
#include "util/error.h"

namespace dnd::fuzz {
namespace {

// Writes the sections as ROOT/sensors/<names[i]> and reads the capture; with `poses`, builds
// the pose timelines and queries every sensor at every trajectory timestamp and between them.
int FuzzKaptureFiles(const uint8_t* data, size_t size, const std::vector<std::string>& names,
                     bool poses) {
  const std::vector<std::string> sections = SplitFuzzSections(data, size, names.size());
  const auto root = FreshFuzzDir();
  for (size_t i = 0; i < names.size(); ++i) {
    // sensors.txt is always written (even empty) so that the reader gets past "no capture".
    if (i == 0) {
      WriteFuzzFile(root / "sensors" / names[i], sections[i]);
    } else {
      WriteFuzzFileIfAny(root / "sensors" / names[i], sections[i]);
    }
  }
  try {
    const KaptureCapture capture = ReadKapture(root);
    for (const auto& [id, sensor] : capture.sensors) (void)capture.Sensor(id);
    if (poses) {
      for (TimestampUnit unit : {TimestampUnit::kMicroseconds, TimestampUnit::kSequence}) {
        const KapturePoses timelines(capture, unit, 1'000'000'000);
        for (const auto& [sensor_id, sensor] : capture.sensors) {
          if (!timelines.HasTrajectory(sensor_id)) continue;
          for (const auto& [device, rows] : capture.trajectories) {
            for (const auto& [timestamp, pose] : rows) {
              (void)timelines.SensorFromWorld(sensor_id, timestamp);
              if (timestamp < INT64_MAX) (void)timelines.SensorFromWorld(sensor_id, timestamp + 1);
            }
          }
        }
      }
    }
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace

int FuzzKaptureSensors(const uint8_t* data, size_t size) {
  return FuzzKaptureFiles(data, size, {"sensors.txt"}, false);
}

int FuzzKaptureRigs(const uint8_t* data, size_t size) {
  return FuzzKaptureFiles(data, size, {"sensors.txt", "rigs.txt"}, true);
}

int FuzzKaptureTrajectories(const uint8_t* data, size_t size) {
  return FuzzKaptureFiles(data, size, {"sensors.txt", "rigs.txt", "trajectories.txt"}, true);
}

int FuzzKaptureRecords(const uint8_t* data, size_t size) {
  return FuzzKaptureFiles(
      data, size, {"sensors.txt", "records_camera.txt", "records_lidar.txt", "records_depth.txt"},
      false);
}

}  // namespace dnd::fuzz

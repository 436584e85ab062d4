#include "pack/pack_format.h"

#include <cmath>
#include <cstring>

#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {
namespace {

std::string ShapeText(const std::vector<int64_t>& shape) {
  std::vector<std::string> parts;
  for (int64_t s : shape) parts.push_back(std::to_string(s));
  return "(" + Join(parts, ", ") + ")";
}

void CheckArray(const NpyArray& array, NpyDtype dtype, const std::vector<int64_t>& shape,
                const std::filesystem::path& path) {
  Check(array.dtype == dtype, path.string(), ": dtype ", NpyDtypeDescr(array.dtype), ", expected ",
        NpyDtypeDescr(dtype));
  Check(array.shape == shape, path.string(), ": shape ", ShapeText(array.shape), ", expected ",
        ShapeText(shape));
}

NpyArray ReadChecked(const std::filesystem::path& path, NpyDtype dtype,
                     const std::vector<int64_t>& shape) {
  NpyArray array = ReadNpy(path);
  CheckArray(array, dtype, shape, path);
  return array;
}

}  // namespace

std::vector<int64_t> PackData::CentreIndices() const {
  std::vector<int64_t> indices;
  const uint8_t* centre = is_centre.As<uint8_t>();
  for (int64_t i = 0; i < NumFrames(); ++i) {
    if (centre[i] != 0) indices.push_back(i);
  }
  return indices;
}

PackData ReadPack(const std::filesystem::path& dir) {
  const std::filesystem::path manifest_path = dir / kPackManifestFileName;
  Check(std::filesystem::is_regular_file(manifest_path), dir.string(),
        ": not a pack (no manifest.json; make one with `dnd pack`)");
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    Check(!PackNameMentionsGt(name) && !StartsWith(ToLower(name), "gt"), entry.path().string(),
          ": a pack never holds ground truth; refusing to read a pack with gt files");
  }
  PackData pack;
  pack.dir = dir;
  pack.manifest = PackManifestFromJson(ReadFileToString(manifest_path), manifest_path.string());
  const PackManifest& m = pack.manifest;
  const int64_t n = pack.NumFrames();
  const int64_t h = m.height;
  const int64_t w = m.width;
  Check(n > 0, manifest_path.string(), ": the pack has no frames");
  pack.is_centre = ReadChecked(dir / "is_centre.npy", NpyDtype::kUint8, {n});
  pack.intrinsics = ReadChecked(dir / "intrinsics.npy", NpyDtype::kFloat64, {n, 4});
  pack.source_size = ReadChecked(dir / "source_size.npy", NpyDtype::kInt32, {n, 2});
  pack.neighbors = ReadChecked(dir / "neighbors.npy", NpyDtype::kInt32, {n, 2});
  pack.tp_from_t = ReadChecked(dir / "tp_from_t.npy", NpyDtype::kFloat64, {n, 2, 4, 4});
  pack.cam_up = ReadChecked(dir / "cam_up.npy", NpyDtype::kFloat64, {n, 3});
  int64_t centres = 0;
  for (int64_t i = 0; i < n; ++i) centres += pack.is_centre.As<uint8_t>()[i] != 0 ? 1 : 0;
  Check(centres == m.centre_count, manifest_path.string(), ": centre_count ", m.centre_count,
        " but is_centre.npy marks ", centres);
  const int32_t* neighbors = pack.neighbors.As<int32_t>();
  for (int64_t i = 0; i < 2 * n; ++i) {
    Check(neighbors[i] >= -1 && neighbors[i] < n, (dir / "neighbors.npy").string(), ": frame ",
          i / 2, " has neighbour index ", neighbors[i], " outside [-1, ", n, ")");
  }

  pack.rgb = MakeNpyArray(NpyDtype::kUint8, {n, h, w, 3});
  pack.mask = MakeNpyArray(NpyDtype::kUint8, {n, h, w});
  pack.sparse = MakeNpyArray(NpyDtype::kFloat32, {n, h, w});
  pack.flow = MakeNpyArray(NpyDtype::kFloat16, {n, 2, h, w, 2});
  for (int64_t shard = 0; shard < m.NumShards(); ++shard) {
    const int64_t first = shard * m.frames_per_shard;
    const int64_t count = std::min(m.frames_per_shard, n - first);
    const NpyArray rgb =
        ReadChecked(dir / PackShardFileName("rgb", shard), NpyDtype::kUint8, {count, h, w, 3});
    std::memcpy(pack.rgb.data.data() + first * h * w * 3, rgb.data.data(), rgb.data.size());
    const NpyArray mask =
        ReadChecked(dir / PackShardFileName("mask", shard), NpyDtype::kUint8, {count, h, w});
    std::memcpy(pack.mask.data.data() + first * h * w, mask.data.data(), mask.data.size());
    const NpyArray flow = ReadChecked(dir / PackShardFileName("flow", shard), NpyDtype::kFloat16,
                                      {count, 2, h, w, 2});
    std::memcpy(pack.flow.data.data() + first * h * w * 8, flow.data.data(), flow.data.size());
    const std::filesystem::path offsets_path = dir / PackShardFileName("sparse_offsets", shard);
    const NpyArray offsets = ReadChecked(offsets_path, NpyDtype::kInt64, {count + 1});
    const std::filesystem::path points_path = dir / PackShardFileName("sparse_points", shard);
    const NpyArray points = ReadNpy(points_path);
    Check(points.dtype == NpyDtype::kFloat32 && points.shape.size() == 2 && points.shape[1] == 3,
          points_path.string(), ": expected float32 (P, 3)");
    const int64_t* offset = offsets.As<int64_t>();
    Check(offset[0] == 0 && offset[count] == points.shape[0], offsets_path.string(),
          ": offsets must start at 0 and end at the number of points ", points.shape[0]);
    const float* p = points.As<float>();
    float* sparse = pack.sparse.MutableAs<float>();
    for (int64_t i = 0; i < count; ++i) {
      Check(offset[i] <= offset[i + 1], offsets_path.string(), ": offsets decrease at ", i);
      for (int64_t k = offset[i]; k < offset[i + 1]; ++k) {
        const float x = p[3 * k];
        const float y = p[3 * k + 1];
        const float depth = p[3 * k + 2];
        Check(x >= 0 && x < w && y >= 0 && y < h && std::floor(x) == x && std::floor(y) == y &&
                  std::isfinite(depth) && depth > 0,
              points_path.string(), ": point ", k, " (", x, ", ", y, ", ", depth,
              ") is not a valid pixel with a positive depth");
        sparse[((first + i) * h + static_cast<int64_t>(y)) * w + static_cast<int64_t>(x)] = depth;
      }
    }
  }
  return pack;
}

}  // namespace dnd

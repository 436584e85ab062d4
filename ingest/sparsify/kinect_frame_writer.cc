#include "ingest/sparsify/kinect_frame_writer.h"

#include <set>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

void FillMaskStats(const InstanceMask& mask, FrameStats* stats) {
  std::set<uint16_t> ids;
  int64_t person_pixels = 0;
  for (uint16_t v : mask.data) {
    if (v == 0) continue;
    ++person_pixels;
    ids.insert(v);
  }
  stats->num_people = static_cast<int64_t>(ids.size());
  stats->crowd_density =
      mask.NumPixels() == 0 ? 0.0 : static_cast<double>(person_pixels) / mask.NumPixels();
}

void WriteKinectFrame(const std::filesystem::path& split_dir, const RgbImage& rgb,
                      const DepthMap& gt, const InstanceMask* mask,
                      const KinectFrameOptions& options, FrameRecord* frame,
                      SiftSparsifyStats* sift_stats, const DepthMap* sparse_from) {
  const std::string& id = frame->id;
  Check(rgb.width == frame->camera.width && rgb.height == frame->camera.height, "frame ", id,
        ": image is ", rgb.width, "x", rgb.height, " but the camera is ", frame->camera.width, "x",
        frame->camera.height);
  Check(gt.width == rgb.width && gt.height == rgb.height, "frame ", id, ": depth is ", gt.width,
        "x", gt.height, " but the image is ", rgb.width, "x", rgb.height);
  if (mask != nullptr) {
    Check(mask->width == rgb.width && mask->height == rgb.height, "frame ", id, ": mask is ",
          mask->width, "x", mask->height, " but the image is ", rgb.width, "x", rgb.height);
  }
  const std::string ext = DepthFormatExtension(options.depth_encoding.format);
  frame->rgb = "rgb/" + id + ".png";
  frame->gt = "gt/" + id + ext;
  frame->sparse = "sparse/" + id + ext;
  if (!options.rgb_png_to_copy.empty()) {
    WriteFileAtomic(split_dir / frame->rgb, ReadFileToString(options.rgb_png_to_copy));
  } else {
    WriteRgb(split_dir / frame->rgb, rgb);
  }
  WriteDepth(split_dir / frame->gt, gt, options.depth_encoding);
  SiftSparsifyStats stats;
  const DepthMap& source = sparse_from != nullptr ? *sparse_from : gt;
  const DepthMap sparse = SparsifyAtSiftKeypoints(rgb, source, mask, options.sift, &stats);
  WriteDepth(split_dir / frame->sparse, sparse, options.depth_encoding);
  if (sift_stats != nullptr) *sift_stats = stats;
  frame->stats.num_gt = CountValidDepth(gt);
  frame->stats.num_sparse = CountValidDepth(sparse);
  if (mask != nullptr) {
    frame->mask = "mask/" + id + ".png";
    WriteInstanceMask(split_dir / frame->mask, *mask);
    FillMaskStats(*mask, &frame->stats);
  }
}

}  // namespace dnd

#include "core_io/depth_io.h"

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "core_io/float_tiff.h"
#include "core_io/image_io.h"
#include "core_io/png_gray.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/npy.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

void CheckReadable(const fs::path& path) {
  const int64_t size = FileSizeOrMinusOne(path);
  if (size < 0) Fail(path.string(), ": depth file does not exist");
  if (size == 0) Fail(path.string(), ": depth file is empty (0 bytes)");
}

void CheckSize(const fs::path& path, const DepthMap& depth, int width, int height) {
  if (width > 0 && height > 0 && (depth.width != width || depth.height != height)) {
    Fail(path.string(), ": depth map is ", depth.width, "x", depth.height, ", expected ", width,
         "x", height);
  }
}

DepthMap ReadFloatImage(const fs::path& path) {
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) Fail(path.string(), ": cannot open as an image: ", OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.nchannels != 1) {
    Fail(path.string(), ": depth image has ", spec.nchannels, " channels, expected 1");
  }
  DepthMap depth(spec.width, spec.height, 1, 0.0f);
  const bool read = input->read_image(0, 0, 0, 1, OIIO::TypeDesc::FLOAT, depth.data.data());
  // Some readers fill missing strips with zeros and only record an error. Every pending message
  // is taken here: OpenImageIO prints the ones left at exit, after the one error line.
  std::string error = input->geterror();
  while (input->has_error()) (void)input->geterror();
  (void)OIIO::geterror();
  if (!read || !error.empty()) {
    const size_t newline = error.find('\n');
    if (newline != std::string::npos) error = error.substr(0, newline);
    Fail(path.string(), ": cannot read pixels (truncated or corrupt?): ", error);
  }
  input->close();
  return depth;
}

void WriteFloatImage(const fs::path& path, const DepthMap& depth, const std::string& format) {
  WriteViaTemporary(path, [&](const fs::path& tmp) {
    auto output = OIIO::ImageOutput::create(tmp.string());
    if (!output) Fail(path.string(), ": no writer for this format: ", OIIO::geterror());
    OIIO::ImageSpec spec(depth.width, depth.height, 1, OIIO::TypeDesc::FLOAT);
    spec.attribute("compression", format == "exr" ? "zip" : "none");
    // A fixed time stamp keeps files byte-identical between runs (OpenImageIO writes the
    // current time otherwise), so generated data can be compared byte for byte.
    spec.attribute("DateTime", "2000:01:01 00:00:00");
    if (!output->open(tmp.string(), spec) ||
        !output->write_image(OIIO::TypeDesc::FLOAT, depth.data.data()) || !output->close()) {
      Fail(path.string(), ": write failed: ", output->geterror());
    }
  });
}

DepthMap DepthFromNpy(const NpyArray& array, const fs::path& path, double scale) {
  if (array.shape.size() != 2) {
    Fail(path.string(), ": depth .npy must have shape (H, W), got ", array.shape.size(),
         " dimensions");
  }
  // An empty map (a 0 in the shape) holds no depth, and a side must fit an int.
  if (array.shape[0] <= 0 || array.shape[1] <= 0 ||
      array.shape[0] > std::numeric_limits<int>::max() ||
      array.shape[1] > std::numeric_limits<int>::max()) {
    Fail(path.string(), ": depth .npy has shape (", array.shape[0], ", ", array.shape[1],
         "); a depth map needs 1 to 2^31-1 rows and columns");
  }
  DepthMap depth(static_cast<int>(array.shape[1]), static_cast<int>(array.shape[0]), 1, 0.0f);
  const size_t n = depth.NumPixels();
  switch (array.dtype) {
    case NpyDtype::kFloat32:
      std::memcpy(depth.data.data(), array.data.data(), n * 4);
      break;
    case NpyDtype::kFloat16:
      for (size_t i = 0; i < n; ++i) depth.data[i] = HalfToFloat(array.As<uint16_t>()[i]);
      break;
    case NpyDtype::kFloat64:
      for (size_t i = 0; i < n; ++i) depth.data[i] = static_cast<float>(array.As<double>()[i]);
      break;
    case NpyDtype::kUint16:
      if (scale <= 0) Fail(path.string(), ": uint16 depth .npy needs a scale (values per metre)");
      for (size_t i = 0; i < n; ++i) {
        depth.data[i] = static_cast<float>(array.As<uint16_t>()[i] / scale);
      }
      break;
    default:
      Fail(path.string(), ": unsupported dtype for a depth map (float32, float16, uint16)");
  }
  return depth;
}

}  // namespace

DepthEncoding DefaultDepthEncoding() {
  DepthEncoding encoding;
  encoding.format = "tiff";
  encoding.scale = 0.0;
  return encoding;
}

std::string DepthFormatExtension(const std::string& format) {
  if (format == "tiff") return ".tiff";
  if (format == "exr") return ".exr";
  if (format == "png16") return ".png";
  if (format == "npy") return ".npy";
  if (format == "kapture_depth") return ".depth";
  Fail("unknown depth format '", format, "' (tiff, exr, png16, npy, kapture_depth)");
}

std::string DepthFormatFromPath(const fs::path& path) {
  const std::string ext = ToLower(path.extension().string());
  if (ext == ".tif" || ext == ".tiff") return "tiff";
  if (ext == ".exr") return "exr";
  if (ext == ".png") return "png16";
  if (ext == ".npy") return "npy";
  if (ext == ".depth") return "kapture_depth";
  Fail(path.string(), ": unknown depth file extension '", ext, "'");
}

DepthMap ReadDepth(const fs::path& path, const DepthEncoding& encoding, int width, int height) {
  DepthMap depth;
  ReadDepthInto(path, encoding, width, height, &depth);
  return depth;
}

void ReadDepthInto(const fs::path& path, const DepthEncoding& encoding, int width, int height,
                   DepthMap* out) {
  const std::string format = encoding.format == "auto" || encoding.format.empty()
                                 ? DepthFormatFromPath(path)
                                 : encoding.format;
  CheckReadable(path);
  DepthMap& depth = *out;
  if (format == "tiff") {
    // Float32 TIFF straight through libtiff into the buffer `out` holds; other layouts
    // through OpenImageIO.
    if (!ReadFloatTiff(path, &depth)) depth = ReadFloatImage(path);
  } else if (format == "exr") {
    depth = ReadFloatImage(path);
  } else if (format == "png16") {
    if (encoding.scale <= 0) Fail(path.string(), ": png16 depth needs a scale (values per metre)");
    CheckPngComplete(path);
    // 16-bit greyscale through core_io/png_gray.h; other PNGs to OpenCV, which decodes or
    // refuses them as before.
    const std::string bytes = ReadFileToString(path);
    InstanceMask values;
    int bit_depth = 0;
    if (DecodeGrayPng(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), &values,
                      &bit_depth) &&
        bit_depth == 16) {
      depth = DepthMap(values.width, values.height, 1, 0.0f);
      for (size_t i = 0; i < values.data.size(); ++i) {
        depth.data[i] = static_cast<float>(values.data[i] / encoding.scale);
      }
      CheckSize(path, depth, width, height);
      return;
    }
    const cv::Mat mat = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_UNCHANGED);
    if (mat.empty()) Fail(path.string(), ": cannot decode PNG (truncated or corrupt?)");
    if (mat.type() != CV_16UC1) {
      Fail(path.string(), ": depth PNG must be 16-bit single-channel, got ", mat.elemSize1() * 8,
           "-bit with ", mat.channels(), " channel(s)");
    }
    depth = DepthMap(mat.cols, mat.rows, 1, 0.0f);
    for (int y = 0; y < mat.rows; ++y) {
      const uint16_t* row = mat.ptr<uint16_t>(y);
      for (int x = 0; x < mat.cols; ++x) {
        depth.at(x, y) = static_cast<float>(row[x] / encoding.scale);
      }
    }
  } else if (format == "npy") {
    depth = DepthFromNpy(ReadNpy(path), path, encoding.scale);
  } else if (format == "kapture_depth") {
    if (width <= 0 || height <= 0) {
      Fail(path.string(), ": a kapture .depth file needs the camera size to be read");
    }
    const std::string bytes = ReadFileToString(path);
    const size_t expected = static_cast<size_t>(width) * height * 4;
    if (bytes.size() != expected) {
      Fail(path.string(), ": .depth file has ", bytes.size(), " bytes, a ", width, "x", height,
           " float32 map needs ", expected);
    }
    depth = DepthMap(width, height, 1, 0.0f);
    std::memcpy(depth.data.data(), bytes.data(), expected);
  } else {
    Fail(path.string(), ": unknown depth format '", format, "'");
  }
  CheckSize(path, depth, width, height);
}

void WriteDepth(const fs::path& path, const DepthMap& depth, const DepthEncoding& encoding) {
  Check(depth.channels == 1 && depth.data.size() == depth.NumPixels(), path.string(),
        ": depth map must have one channel");
  const std::string format =
      encoding.format == "auto" ? DepthFormatFromPath(path) : encoding.format;
  if (format == "tiff" || format == "exr") {
    WriteFloatImage(path, depth, format);
  } else if (format == "png16") {
    if (encoding.scale <= 0) Fail(path.string(), ": png16 depth needs a scale (values per metre)");
    cv::Mat mat(depth.height, depth.width, CV_16UC1);
    for (int y = 0; y < depth.height; ++y) {
      uint16_t* row = mat.ptr<uint16_t>(y);
      for (int x = 0; x < depth.width; ++x) {
        const double value = std::round(static_cast<double>(depth.at(x, y)) * encoding.scale);
        row[x] = (std::isfinite(value) && value > 0 && value <= 65535)
                     ? static_cast<uint16_t>(value)
                     : 0;
      }
    }
    WriteViaTemporary(path, [&](const fs::path& tmp) {
      if (!cv::imwrite(tmp.string(), mat)) Fail(path.string(), ": PNG write failed");
    });
  } else if (format == "npy") {
    NpyArray array = MakeNpyArray(NpyDtype::kFloat32, {depth.height, depth.width});
    std::memcpy(array.data.data(), depth.data.data(), depth.NumPixels() * 4);
    WriteNpy(path, array);
  } else if (format == "kapture_depth") {
    WriteFileAtomic(
        path, std::string(reinterpret_cast<const char*>(depth.data.data()), depth.NumPixels() * 4));
  } else {
    Fail(path.string(), ": unknown depth format '", format, "'");
  }
}

std::vector<DepthMap> ReadDepthStack(const fs::path& path, double scale) {
  CheckReadable(path);
  const NpyArray array = ReadNpy(path);
  if (array.shape.size() != 3) {
    Fail(path.string(), ": a depth stack must have shape (N, H, W), got ", array.shape.size(),
         " dimensions");
  }
  const int64_t n = array.shape[0], h = array.shape[1], w = array.shape[2];
  if (n > 0 && (h <= 0 || w <= 0)) {
    Fail(path.string(), ": depth stack has shape (", n, ", ", h, ", ", w,
         "); its maps need at least one row and column");
  }
  std::vector<DepthMap> out;
  out.reserve(static_cast<size_t>(n));
  const size_t element = NpyDtypeSize(array.dtype);
  for (int64_t i = 0; i < n; ++i) {
    NpyArray slice;
    slice.dtype = array.dtype;
    slice.shape = {h, w};
    const size_t bytes = static_cast<size_t>(h * w) * element;
    slice.data.assign(array.data.begin() + static_cast<std::ptrdiff_t>(i * bytes),
                      array.data.begin() + static_cast<std::ptrdiff_t>((i + 1) * bytes));
    out.push_back(DepthFromNpy(slice, path, scale));
  }
  return out;
}

void WriteDepthStack(const fs::path& path, const std::vector<DepthMap>& depths) {
  const int64_t n = static_cast<int64_t>(depths.size());
  const int h = n > 0 ? depths[0].height : 0;
  const int w = n > 0 ? depths[0].width : 0;
  NpyArray array = MakeNpyArray(NpyDtype::kFloat32, {n, h, w});
  for (int64_t i = 0; i < n; ++i) {
    Check(depths[i].width == w && depths[i].height == h, path.string(),
          ": all maps of a depth stack must have the same size");
    std::memcpy(array.data.data() + static_cast<size_t>(i) * w * h * 4, depths[i].data.data(),
                static_cast<size_t>(w) * h * 4);
  }
  WriteNpy(path, array);
}

}  // namespace dnd

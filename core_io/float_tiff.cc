#include "core_io/float_tiff.h"

#include <tiffio.h>

#include <cstdarg>
#include <cstdio>
#include <memory>
#include <string>

#include "util/error.h"

namespace dnd {

namespace {

// Keeps libtiff's first error message instead of printing it.
int KeepFirstError(TIFF*, void* user_data, const char*, const char* format, va_list args) {
  std::string* error = static_cast<std::string*>(user_data);
  if (error->empty()) {
    char text[512];
    std::vsnprintf(text, sizeof(text), format, args);
    *error = text;
  }
  return 1;
}

int IgnoreWarning(TIFF*, void*, const char*, const char*, va_list) { return 1; }

}  // namespace

bool ReadFloatTiff(const std::filesystem::path& path, DepthMap* depth) {
  std::string error;
  TIFFOpenOptions* open_options = TIFFOpenOptionsAlloc();
  TIFFOpenOptionsSetErrorHandlerExtR(open_options, KeepFirstError, &error);
  TIFFOpenOptionsSetWarningHandlerExtR(open_options, IgnoreWarning, nullptr);
  // "m": read() the strips straight into the depth map instead of copying them out of a
  // mapping of the file (libtiff's shortcut for uncompressed strips).
  std::unique_ptr<TIFF, void (*)(TIFF*)> tiff(TIFFOpenExt(path.c_str(), "rm", open_options),
                                              TIFFClose);
  TIFFOpenOptionsFree(open_options);
  if (tiff == nullptr) Fail(path.string(), ": cannot open as a TIFF: ", error);
  uint32_t width = 0, height = 0;
  uint16_t channels = 1, bits = 0, format = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG;
  TIFFGetField(tiff.get(), TIFFTAG_IMAGEWIDTH, &width);
  TIFFGetField(tiff.get(), TIFFTAG_IMAGELENGTH, &height);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_SAMPLESPERPIXEL, &channels);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_BITSPERSAMPLE, &bits);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_SAMPLEFORMAT, &format);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_PLANARCONFIG, &planar);
  if (TIFFIsTiled(tiff.get()) || channels != 1 || bits != 32 || format != SAMPLEFORMAT_IEEEFP ||
      width == 0 || height == 0 || width > (1u << 20) || height > (1u << 20)) {
    return false;
  }
  // Into the buffer `depth` holds (its size is all the strips fill, so a reused buffer is
  // overwritten whole and a fresh one is zeroed once, by resize).
  DepthMap& out = *depth;
  out.width = static_cast<int>(width);
  out.height = static_cast<int>(height);
  out.channels = 1;
  out.data.resize(static_cast<size_t>(width) * height);
  const tstrip_t strips = TIFFNumberOfStrips(tiff.get());
  const tmsize_t total = static_cast<tmsize_t>(out.data.size() * sizeof(float));
  char* dst = reinterpret_cast<char*>(out.data.data());
  tmsize_t offset = 0;
  for (tstrip_t s = 0; s < strips && offset < total; ++s) {
    const tmsize_t got = TIFFReadEncodedStrip(tiff.get(), s, dst + offset, total - offset);
    if (got < 0 || !error.empty()) {
      Fail(path.string(), ": cannot read pixels (truncated or corrupt?): strip ", s, ": ",
           error.empty() ? "read failed" : error);
    }
    offset += got;
  }
  if (offset != total) {
    Fail(path.string(), ": cannot read pixels (truncated or corrupt?): ", offset, " of ", total,
         " bytes in the strips");
  }
  return true;
}

}  // namespace dnd

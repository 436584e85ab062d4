#include "core_io/png_gray.h"

#include <libdeflate.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <memory>

namespace dnd {

namespace {

std::atomic<int64_t> fast_decodes{0};

uint32_t BigEndian32(const uint8_t* p) {
  return (static_cast<uint32_t>(p[0]) << 24) | (static_cast<uint32_t>(p[1]) << 16) |
         (static_cast<uint32_t>(p[2]) << 8) | static_cast<uint32_t>(p[3]);
}

bool ChunkIs(const uint8_t* type, const char* name) { return std::memcmp(type, name, 4) == 0; }

// Ancillary chunks that change nothing in the decoded values.
bool IsHarmlessAncillary(const uint8_t* type) {
  return ChunkIs(type, "tEXt") || ChunkIs(type, "zTXt") || ChunkIs(type, "iTXt") ||
         ChunkIs(type, "tIME") || ChunkIs(type, "pHYs");
}

// Per-thread buffers, kept between calls so that a loop over images allocates (and faults in)
// its memory once.
struct Scratch {
  std::vector<uint8_t> image_data;
  std::vector<uint8_t> filtered;
  std::unique_ptr<libdeflate_decompressor, void (*)(libdeflate_decompressor*)> inflater{
      nullptr, libdeflate_free_decompressor};
};

Scratch& ThreadScratch() {
  thread_local Scratch scratch;
  return scratch;
}

uint8_t Paeth(uint8_t a, uint8_t b, uint8_t c) {
  const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

// Undoes the filter of one row of `stride` bytes in place; `prior` is the row above,
// reconstructed (zeros for the first row); `bpp` bytes per pixel. Returns false for an unknown
// filter type.
template <int bpp>
bool Unfilter(uint8_t filter, uint8_t* row, const uint8_t* prior, size_t stride) {
  switch (filter) {
    case 0:
      return true;
    case 1:
      for (size_t i = bpp; i < stride; ++i) row[i] = static_cast<uint8_t>(row[i] + row[i - bpp]);
      return true;
    case 2:
      for (size_t i = 0; i < stride; ++i) row[i] = static_cast<uint8_t>(row[i] + prior[i]);
      return true;
    case 3:
      for (size_t i = 0; i < bpp; ++i) row[i] = static_cast<uint8_t>(row[i] + (prior[i] >> 1));
      for (size_t i = bpp; i < stride; ++i) {
        row[i] = static_cast<uint8_t>(row[i] + ((row[i - bpp] + prior[i]) >> 1));
      }
      return true;
    case 4:
      for (size_t i = 0; i < bpp; ++i) row[i] = static_cast<uint8_t>(row[i] + prior[i]);
      for (size_t i = bpp; i < stride; ++i) {
        row[i] = static_cast<uint8_t>(row[i] + Paeth(row[i - bpp], prior[i], prior[i - bpp]));
      }
      return true;
    default:
      return false;
  }
}

// Unfilters `height` rows of `stride` bytes, each after its filter byte, in place.
template <int bpp>
bool UnfilterRows(uint8_t* data, size_t stride, size_t height, const uint8_t* zeros) {
  const uint8_t* prior = zeros;
  for (size_t y = 0; y < height; ++y) {
    uint8_t* row = data + y * (stride + 1);
    if (!Unfilter<bpp>(row[0], row + 1, prior, stride)) return false;
    prior = row + 1;
  }
  return true;
}

}  // namespace

bool DecodeGrayPng(const uint8_t* bytes, size_t size, InstanceMask* out, int* bit_depth_out) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 8 + 25 + 12 || std::memcmp(bytes, kSignature, 8) != 0) return false;
  Scratch& scratch = ThreadScratch();
  uint32_t width = 0, height = 0;
  int bit_depth = 0;
  const uint8_t* idat = nullptr;
  size_t idat_size = 0;
  int idat_chunks = 0;
  bool idat_ended = false, have_header = false, have_end = false;
  scratch.image_data.clear();
  for (size_t at = 8; at < size;) {
    if (size - at < 12) return false;
    const uint32_t length = BigEndian32(bytes + at);
    if (length > size - at - 12) return false;
    const uint8_t* type = bytes + at + 4;
    const uint8_t* data = type + 4;
    if (libdeflate_crc32(0, type, length + 4) != BigEndian32(data + length)) return false;
    if (!have_header) {
      if (!ChunkIs(type, "IHDR") || length != 13) return false;
      width = BigEndian32(data);
      height = BigEndian32(data + 4);
      bit_depth = data[8];
      // Greyscale, deflate, adaptive filtering, not interlaced.
      if (data[9] != 0 || data[10] != 0 || data[11] != 0 || data[12] != 0) return false;
      if (bit_depth != 8 && bit_depth != 16) return false;
      if (width == 0 || height == 0 || width > (1u << 16) || height > (1u << 16) ||
          static_cast<uint64_t>(width) * height > (1ull << 28)) {
        return false;
      }
      have_header = true;
    } else if (ChunkIs(type, "IDAT")) {
      if (idat_ended) return false;
      if (idat_chunks++ == 0) {
        idat = data;
        idat_size = length;
      } else {
        if (idat_chunks == 2) scratch.image_data.assign(idat, idat + idat_size);
        scratch.image_data.insert(scratch.image_data.end(), data, data + length);
      }
    } else if (ChunkIs(type, "IEND")) {
      have_end = at + 12 + length == size;
      break;
    } else if (IsHarmlessAncillary(type)) {
      if (idat_chunks > 0) idat_ended = true;
    } else {
      return false;
    }
    at += 12 + static_cast<size_t>(length);
  }
  if (!have_end || idat_chunks == 0) return false;
  if (idat_chunks > 1) {
    idat = scratch.image_data.data();
    idat_size = scratch.image_data.size();
  }
  const size_t bpp = bit_depth / 8;
  const size_t stride = static_cast<size_t>(width) * bpp;
  const size_t expected = (stride + 1) * height;
  // Deflate expands at most 1032:1: a header promising more than its data can hold is left to
  // libpng instead of allocating for it.
  if (expected / 1032 > idat_size + 64) return false;
  if (scratch.filtered.size() < expected + stride) scratch.filtered.resize(expected + stride);
  if (scratch.inflater == nullptr) scratch.inflater.reset(libdeflate_alloc_decompressor());
  if (scratch.inflater == nullptr) return false;
  size_t in_used = 0, out_used = 0;
  if (libdeflate_zlib_decompress_ex(scratch.inflater.get(), idat, idat_size,
                                    scratch.filtered.data(), expected, &in_used,
                                    &out_used) != LIBDEFLATE_SUCCESS ||
      in_used != idat_size || out_used != expected) {
    return false;
  }
  // The `stride` bytes after the image are the zero row above the first one.
  uint8_t* zeros = scratch.filtered.data() + expected;
  std::memset(zeros, 0, stride);
  const bool unfiltered = bpp == 2 ? UnfilterRows<2>(scratch.filtered.data(), stride, height, zeros)
                                   : UnfilterRows<1>(scratch.filtered.data(), stride, height, zeros);
  if (!unfiltered) return false;
  out->width = static_cast<int>(width);
  out->height = static_cast<int>(height);
  out->channels = 1;
  out->data.resize(static_cast<size_t>(width) * height);
  uint16_t* dst = out->data.data();
  for (size_t y = 0; y < height; ++y) {
    const uint8_t* row = scratch.filtered.data() + y * (stride + 1) + 1;
    uint16_t* dst_row = dst + y * width;
    if (bpp == 2) {
      for (size_t x = 0; x < width; ++x) {
        dst_row[x] = static_cast<uint16_t>((row[2 * x] << 8) | row[2 * x + 1]);
      }
    } else {
      for (size_t x = 0; x < width; ++x) dst_row[x] = row[x];
    }
  }
  if (bit_depth_out != nullptr) *bit_depth_out = bit_depth;
  fast_decodes.fetch_add(1, std::memory_order_relaxed);
  return true;
}

int64_t GrayPngFastDecodes() { return fast_decodes.load(std::memory_order_relaxed); }

}  // namespace dnd

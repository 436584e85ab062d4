#include "synth/float_tiff.h"

#include <cstdint>
#include <vector>

namespace dnd {

std::string EncodeFloatTiff(const DepthMap& depth) {
  struct Entry {
    uint16_t tag, type;
    uint32_t count, value;
  };
  const uint32_t width = static_cast<uint32_t>(depth.width);
  const uint32_t height = static_cast<uint32_t>(depth.height);
  const uint32_t data_bytes = width * height * 4;
  const std::vector<Entry> entries = {
      {256, 4, 1, width}, {257, 4, 1, height}, {258, 3, 1, 32},
      {259, 3, 1, 1},     {262, 3, 1, 1},      {273, 4, 1, 0 /* strip offset */},
      {277, 3, 1, 1},     {278, 4, 1, height}, {279, 4, 1, data_bytes},
      {284, 3, 1, 1},     {339, 3, 1, 3}};
  const uint32_t ifd_offset = 8;
  const uint32_t data_offset = ifd_offset + 2 + 12 * static_cast<uint32_t>(entries.size()) + 4;
  std::string out;
  auto put16 = [&out](uint16_t v) { out.append(reinterpret_cast<const char*>(&v), 2); };
  auto put32 = [&out](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  out += "II";
  put16(42);
  put32(ifd_offset);
  put16(static_cast<uint16_t>(entries.size()));
  for (const Entry& entry : entries) {
    put16(entry.tag);
    put16(entry.type);
    put32(entry.count);
    const uint32_t value = entry.tag == 273 ? data_offset : entry.value;
    if (entry.type == 3) {
      put16(static_cast<uint16_t>(value));
      put16(0);
    } else {
      put32(value);
    }
  }
  put32(0);  // no next IFD
  out.append(reinterpret_cast<const char*>(depth.data.data()), data_bytes);
  return out;
}

}  // namespace dnd

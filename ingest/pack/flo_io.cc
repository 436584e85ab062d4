#include "ingest/pack/flo_io.h"

#include <cstdint>
#include <cstring>
#include <string>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

constexpr int64_t kMaxFloSide = 100000;

uint32_t LoadLittleEndian32(const char* bytes) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes);
  return static_cast<uint32_t>(b[0]) | (static_cast<uint32_t>(b[1]) << 8) |
         (static_cast<uint32_t>(b[2]) << 16) | (static_cast<uint32_t>(b[3]) << 24);
}

void StoreLittleEndian32(uint32_t value, std::string* out) {
  for (int i = 0; i < 4; ++i) {
    out->push_back(static_cast<char>((value >> (8 * i)) & 0xff));
  }
}

// The first four bytes, non-printable ones as '?' (for error messages).
std::string PrintableTag(const std::string& bytes) {
  std::string tag = bytes.substr(0, 4);
  for (char& c : tag) {
    if (c < 0x20 || c > 0x7e) {
      c = '?';
    }
  }
  return tag;
}

float BitsToFloat(uint32_t bits) {
  float value;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

uint32_t FloatToBits(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits;
}

}  // namespace

FlowField ReadFlo(const std::filesystem::path& path) {
  Check(std::filesystem::is_regular_file(path), path.string(), ": no such .flo file");
  const std::string bytes = ReadFileToString(path);
  Check(bytes.size() >= 12, path.string(), ": truncated .flo file (", bytes.size(),
        " bytes, the header alone is 12)");
  const float tag = BitsToFloat(LoadLittleEndian32(bytes.data()));
  Check(tag == kFloTag, path.string(), ": not a .flo file (tag '", PrintableTag(bytes),
        "', expected 'PIEH' = 202021.25)");
  const int64_t width = static_cast<int32_t>(LoadLittleEndian32(bytes.data() + 4));
  const int64_t height = static_cast<int32_t>(LoadLittleEndian32(bytes.data() + 8));
  Check(width > 0 && height > 0 && width <= kMaxFloSide && height <= kMaxFloSide, path.string(),
        ": bad .flo size ", width, "x", height);
  const uint64_t expected = 12 + 8 * static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
  Check(bytes.size() == expected, path.string(), ": ",
        bytes.size() < expected ? "truncated" : "too long", " .flo file: ", bytes.size(),
        " bytes, ", width, "x", height, " needs ", expected);
  FlowField flow;
  flow.width = static_cast<int>(width);
  flow.height = static_cast<int>(height);
  flow.uv.resize(static_cast<size_t>(2 * width * height));
  for (size_t i = 0; i < flow.uv.size(); ++i) {
    flow.uv[i] = BitsToFloat(LoadLittleEndian32(bytes.data() + 12 + 4 * i));
  }
  return flow;
}

void WriteFlo(const std::filesystem::path& path, const FlowField& flow) {
  Check(flow.width > 0 && flow.height > 0 &&
            flow.uv.size() == 2 * static_cast<size_t>(flow.width) * flow.height,
        path.string(), ": cannot write a .flo of ", flow.width, "x", flow.height, " with ",
        flow.uv.size(), " values");
  std::string bytes;
  bytes.reserve(12 + 4 * flow.uv.size());
  StoreLittleEndian32(FloatToBits(kFloTag), &bytes);
  StoreLittleEndian32(static_cast<uint32_t>(flow.width), &bytes);
  StoreLittleEndian32(static_cast<uint32_t>(flow.height), &bytes);
  for (float value : flow.uv) {
    StoreLittleEndian32(FloatToBits(value), &bytes);
  }
  WriteFileAtomic(path, bytes);
}

}  // namespace dnd

#include "util/npy.h"

#include <cstdint>
#include <cstring>

#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "dnd assumes a little-endian host");

size_t NpyDtypeSize(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kUint8:
      return 1;
    case NpyDtype::kUint16:
      return 2;
    case NpyDtype::kFloat16:
      return 2;
    case NpyDtype::kInt32:
      return 4;
    case NpyDtype::kFloat32:
      return 4;
    case NpyDtype::kInt64:
      return 8;
    case NpyDtype::kFloat64:
      return 8;
  }
  return 0;
}

std::string NpyDtypeDescr(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kUint8:
      return "|u1";
    case NpyDtype::kUint16:
      return "<u2";
    case NpyDtype::kFloat16:
      return "<f2";
    case NpyDtype::kInt32:
      return "<i4";
    case NpyDtype::kFloat32:
      return "<f4";
    case NpyDtype::kInt64:
      return "<i8";
    case NpyDtype::kFloat64:
      return "<f8";
  }
  return "";
}

int64_t NpyArray::NumElements() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

NpyArray MakeNpyArray(NpyDtype dtype, std::vector<int64_t> shape) {
  NpyArray array;
  array.dtype = dtype;
  array.shape = std::move(shape);
  array.data.assign(static_cast<size_t>(array.NumElements()) * NpyDtypeSize(dtype), 0);
  return array;
}

namespace {

// Returns the text of the value after 'key': in a .npy header dict.
std::string HeaderValue(const std::string& header, const std::string& key,
                        const std::string& name) {
  const std::string quoted = "'" + key + "'";
  size_t pos = header.find(quoted);
  if (pos == std::string::npos) Fail(name, ": .npy header has no '", key, "'");
  pos = header.find(':', pos + quoted.size());
  if (pos == std::string::npos) Fail(name, ": malformed .npy header");
  ++pos;
  while (pos < header.size() && header[pos] == ' ') ++pos;
  size_t end = pos;
  if (pos < header.size() && header[pos] == '(') {
    end = header.find(')', pos);
    if (end == std::string::npos) Fail(name, ": malformed shape in .npy header");
    return header.substr(pos + 1, end - pos - 1);
  }
  if (pos < header.size() && header[pos] == '\'') {
    end = header.find('\'', pos + 1);
    if (end == std::string::npos) Fail(name, ": malformed .npy header");
    return header.substr(pos + 1, end - pos - 1);
  }
  while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
  return std::string(Trim(header.substr(pos, end - pos)));
}

NpyDtype ParseDescr(const std::string& descr, const std::string& name) {
  if (descr == "|u1" || descr == "<u1" || descr == "u1") return NpyDtype::kUint8;
  if (descr == "<u2") return NpyDtype::kUint16;
  if (descr == "<f2") return NpyDtype::kFloat16;
  if (descr == "<i4") return NpyDtype::kInt32;
  if (descr == "<f4") return NpyDtype::kFloat32;
  if (descr == "<i8") return NpyDtype::kInt64;
  if (descr == "<f8") return NpyDtype::kFloat64;
  Fail(name, ": unsupported .npy dtype '", descr,
       "' (supported: |u1 <u2 <f2 <i4 <f4 <i8 <f8, little-endian)");
}

}  // namespace

NpyArray ParseNpy(const std::string& bytes, const std::string& name) {
  if (bytes.size() < 10 || std::memcmp(bytes.data(), "\x93NUMPY", 6) != 0) {
    Fail(name, ": not a .npy file (", bytes.size(), " bytes, bad magic)");
  }
  const int major = static_cast<uint8_t>(bytes[6]);
  size_t header_len = 0;
  size_t offset = 0;
  if (major == 1) {
    header_len = static_cast<uint8_t>(bytes[8]) | (static_cast<uint8_t>(bytes[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) Fail(name, ": truncated .npy header");
    uint32_t len = 0;
    std::memcpy(&len, bytes.data() + 8, 4);
    header_len = len;
    offset = 12;
  } else {
    Fail(name, ": unsupported .npy version ", major);
  }
  if (bytes.size() < offset + header_len) Fail(name, ": truncated .npy header");
  const std::string header = bytes.substr(offset, header_len);
  NpyArray array;
  array.dtype = ParseDescr(HeaderValue(header, "descr", name), name);
  const std::string fortran = HeaderValue(header, "fortran_order", name);
  if (fortran != "False") Fail(name, ": Fortran-order .npy arrays are not supported");
  for (const std::string& field : SplitAndTrim(HeaderValue(header, "shape", name), ',')) {
    if (field.empty()) continue;
    const auto dim = ParseInt64(field);
    if (!dim || *dim < 0) Fail(name, ": bad dimension '", field, "' in .npy shape");
    array.shape.push_back(*dim);
  }
  // The data size, refusing shapes whose size overflows (NumElements() would).
  uint64_t expected = NpyDtypeSize(array.dtype);
  for (int64_t dim : array.shape) {
    if (__builtin_mul_overflow(expected, static_cast<uint64_t>(dim), &expected) ||
        expected > static_cast<uint64_t>(INT64_MAX)) {
      Fail(name, ": .npy shape (", HeaderValue(header, "shape", name),
           ") is too large for any file");
    }
  }
  const size_t available = bytes.size() - offset - header_len;
  if (available != expected) {
    Fail(name, ": .npy data has ", available, " bytes, shape and dtype need ", expected,
         available < expected ? " (truncated file)" : " (trailing bytes)");
  }
  array.data.assign(bytes.begin() + static_cast<std::ptrdiff_t>(offset + header_len), bytes.end());
  return array;
}

NpyArray ReadNpy(const std::filesystem::path& path) {
  return ParseNpy(ReadFileToString(path), path.string());
}

std::string SerializeNpy(const NpyArray& array) {
  Check(array.data.size() == static_cast<size_t>(array.NumElements()) * NpyDtypeSize(array.dtype),
        "SerializeNpy: data size does not match shape");
  std::string shape;
  for (size_t i = 0; i < array.shape.size(); ++i) {
    shape += std::to_string(array.shape[i]);
    if (array.shape.size() == 1 || i + 1 < array.shape.size()) shape += ",";
    if (i + 1 < array.shape.size()) shape += " ";
  }
  std::string header = "{'descr': '" + NpyDtypeDescr(array.dtype) +
                       "', 'fortran_order': False, 'shape': (" + shape + "), }";
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  Check(header.size() < 65536, "SerializeNpy: header too long");
  std::string out = "\x93NUMPY";
  out += static_cast<char>(1);
  out += static_cast<char>(0);
  out += static_cast<char>(header.size() & 0xFF);
  out += static_cast<char>((header.size() >> 8) & 0xFF);
  out += header;
  out.append(reinterpret_cast<const char*>(array.data.data()), array.data.size());
  return out;
}

void WriteNpy(const std::filesystem::path& path, const NpyArray& array) {
  WriteFileAtomic(path, SerializeNpy(array));
}

float HalfToFloat(uint16_t half) {
  const uint32_t sign = static_cast<uint32_t>(half & 0x8000) << 16;
  const uint32_t exponent = (half >> 10) & 0x1F;
  uint32_t mantissa = half & 0x3FF;
  uint32_t bits;
  if (exponent == 0) {
    if (mantissa == 0) {
      bits = sign;
    } else {
      int e = -1;
      do {
        ++e;
        mantissa <<= 1;
      } while ((mantissa & 0x400) == 0);
      bits = sign | (static_cast<uint32_t>(127 - 15 - e) << 23) | ((mantissa & 0x3FF) << 13);
    }
  } else if (exponent == 31) {
    bits = sign | 0x7F800000 | (mantissa << 13);
  } else {
    bits = sign | ((exponent + 127 - 15) << 23) | (mantissa << 13);
  }
  float value;
  std::memcpy(&value, &bits, 4);
  return value;
}

uint16_t FloatToHalf(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, 4);
  const uint16_t sign = static_cast<uint16_t>((bits >> 16) & 0x8000);
  const int32_t exponent = static_cast<int32_t>((bits >> 23) & 0xFF);
  uint32_t mantissa = bits & 0x7FFFFF;
  if (exponent == 255) return sign | 0x7C00 | (mantissa ? 0x200 : 0);  // inf / NaN
  const int32_t half_exponent = exponent - 127 + 15;
  if (half_exponent >= 31) return sign | 0x7C00;  // overflow to inf
  if (half_exponent <= 0) {
    if (half_exponent < -10) return sign;  // underflow to zero
    mantissa |= 0x800000;
    const int shift = 14 - half_exponent;
    uint32_t half_mantissa = mantissa >> shift;
    const uint32_t remainder = mantissa & ((1u << shift) - 1);
    const uint32_t halfway = 1u << (shift - 1);
    if (remainder > halfway || (remainder == halfway && (half_mantissa & 1))) ++half_mantissa;
    return sign | static_cast<uint16_t>(half_mantissa);
  }
  uint32_t half = (static_cast<uint32_t>(half_exponent) << 10) | (mantissa >> 13);
  const uint32_t remainder = mantissa & 0x1FFF;
  if (remainder > 0x1000 || (remainder == 0x1000 && (half & 1))) ++half;  // may carry to inf
  return sign | static_cast<uint16_t>(half);
}

}  // namespace dnd

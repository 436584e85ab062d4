// NumPy .npy read/write (format versions 1.0, 2.0 and 3.0; C order only).
//
// Layout of a .npy file: the magic "\x93NUMPY", a major and a minor version byte, the header
// length (uint16 little-endian for 1.0, uint32 for 2.0/3.0), then an ASCII Python dict
// "{'descr': '<f4', 'fortran_order': False, 'shape': (H, W), }" padded with spaces and ended by
// '\n' so that the data starts at a multiple of 64 bytes, then the raw array data.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace dnd {

// Element types dnd reads and writes.
enum class NpyDtype { kUint8, kUint16, kInt32, kInt64, kFloat16, kFloat32, kFloat64 };

// Returns the size of one element of `dtype` in bytes.
size_t NpyDtypeSize(NpyDtype dtype);

// Returns the NumPy descr string of `dtype` ("<f4", "|u1", ...).
std::string NpyDtypeDescr(NpyDtype dtype);

// An n-dimensional array in C order with its raw little-endian bytes.
struct NpyArray {
  NpyDtype dtype = NpyDtype::kFloat32;
  std::vector<int64_t> shape;
  std::vector<uint8_t> data;

  // Returns the number of elements (product of shape; 1 for a 0-d array).
  int64_t NumElements() const;
  // Returns the element pointer reinterpreted as T (the caller checks dtype).
  template <typename T>
  const T* As() const {
    return reinterpret_cast<const T*>(data.data());
  }
  // Returns the mutable element pointer reinterpreted as T.
  template <typename T>
  T* MutableAs() {
    return reinterpret_cast<T*>(data.data());
  }
};

// Creates a zero-filled array of the given type and shape.
NpyArray MakeNpyArray(NpyDtype dtype, std::vector<int64_t> shape);

// Parses .npy bytes; `name` (usually the path) is used in error messages.
NpyArray ParseNpy(const std::string& bytes, const std::string& name);

// Reads a .npy file; throws dnd::Error naming the file when truncated, malformed, Fortran-order
// or of an unsupported dtype.
NpyArray ReadNpy(const std::filesystem::path& path);

// Serialises an array as .npy (version 1.0) bytes.
std::string SerializeNpy(const NpyArray& array);

// Writes an array as a .npy file atomically.
void WriteNpy(const std::filesystem::path& path, const NpyArray& array);

// Converts an IEEE 754 binary16 value to float.
float HalfToFloat(uint16_t half);

// Converts a float to IEEE 754 binary16 with round-to-nearest-even.
uint16_t FloatToHalf(float value);

}  // namespace dnd

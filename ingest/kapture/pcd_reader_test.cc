// ReadPcdSweep (ingest/kapture/pcd_reader.cc): the three PCD encodings give the same sweep as
// PCL, and malformed files (fuzz findings among them) give one error naming the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "ingest/kapture/lidar_ground_truth.h"
#include "util/error.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

TEST(PcdReader, AsciiBinaryAndCompressedEqualPcl) {
  // The same points as ascii, binary and binary_compressed, with a padding field, an unsigned
  // ring and a non-finite point.
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "pcd_reader";
  fs::create_directories(dir);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(-20.0f, 20.0f);
  const int count = 500;
  std::string ascii, binary;
  for (int i = 0; i < count; ++i) {
    float x = unit(rng), y = unit(rng), z = unit(rng), intensity = 0.5f;
    if (i == 17) x = std::numeric_limits<float>::quiet_NaN();
    const uint16_t ring = static_cast<uint16_t>(i % 32);
    const float t = static_cast<float>(i) * 3.3e-5f;
    char line[200];
    std::snprintf(line, sizeof(line), "%.9g %.9g %.9g %.9g %u %.9g\n", x, y, z, intensity,
                  static_cast<unsigned>(ring), t);
    ascii += (i == 17) ? std::string("nan ") + (line + std::string(line).find(' ') + 1) : line;
    char bytes[22];
    std::memcpy(bytes + 0, &x, 4);
    std::memcpy(bytes + 4, &y, 4);
    std::memcpy(bytes + 8, &z, 4);
    std::memcpy(bytes + 12, &intensity, 4);
    std::memcpy(bytes + 16, &ring, 2);
    std::memcpy(bytes + 18, &t, 4);
    binary.append(bytes, 22);
  }
  const std::string header =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity ring t\nSIZE 4 4 4 4 2 4\n"
      "TYPE F F F F U F\nCOUNT 1 1 1 1 1 1\nWIDTH " +
      std::to_string(count) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
      std::to_string(count) + "\n";
  WriteText(dir / "a.pcd", header + "DATA ascii\n" + ascii);
  WriteText(dir / "b.pcd", header + "DATA binary\n" + binary);
  const LidarSweep a = ReadPcdSweep(dir / "a.pcd");
  const LidarSweep b = ReadPcdSweep(dir / "b.pcd");
  ASSERT_EQ(a.points.size(), static_cast<size_t>(count - 1));
  ASSERT_EQ(a.points.size(), b.points.size());
  ASSERT_EQ(a.time_offset_ns.size(), b.time_offset_ns.size());
  for (size_t i = 0; i < a.points.size(); ++i) {
    ASSERT_EQ(a.points[i], b.points[i]) << i;
    ASSERT_EQ(a.time_offset_ns[i], b.time_offset_ns[i]) << i;
  }
  EXPECT_EQ(b.time_offset_ns[99], std::llround(static_cast<double>(100 * 3.3e-5f) * 1e9));
  // The real sweeps of the shared fixtures (binary x y z intensity) read the same both ways.
  for (const char* name : {"251370668.pcd", "251371071.pcd"}) {
    const fs::path real = fs::path(DND_SHARED_DATA_DIR) / "lidar" / name;
    if (!fs::exists(real)) continue;
    const LidarSweep fast = ReadPcdSweep(real);
    const LidarSweep pcl = ReadPcdSweepWithPcl(real);
    ASSERT_GT(fast.points.size(), 1000u);
    ASSERT_EQ(fast.points, pcl.points) << real;
    EXPECT_TRUE(fast.time_offset_ns.empty());
  }
  const LidarSweep b_pcl = ReadPcdSweepWithPcl(dir / "b.pcd");
  ASSERT_EQ(b_pcl.points, b.points);
  ASSERT_EQ(b_pcl.time_offset_ns, b.time_offset_ns);
  // (index 99 is input point 100: point 17 was dropped.)
  // binary_compressed: the same bytes field by field, as LZF literal runs (control byte
  // L - 1 < 32, then L bytes).
  const int64_t step = 22;
  const std::vector<int> field_bytes = {4, 4, 4, 4, 2, 4};
  std::string by_field;
  int64_t offset = 0;
  for (int bytes : field_bytes) {
    for (int i = 0; i < count; ++i) by_field.append(binary, i * step + offset, bytes);
    offset += bytes;
  }
  std::string lzf;
  for (size_t at = 0; at < by_field.size(); at += 32) {
    const size_t run = std::min<size_t>(32, by_field.size() - at);
    lzf += static_cast<char>(run - 1);
    lzf.append(by_field, at, run);
  }
  const uint32_t sizes[2] = {static_cast<uint32_t>(lzf.size()),
                             static_cast<uint32_t>(by_field.size())};
  WriteText(dir / "z.pcd", header + "DATA binary_compressed\n" +
                               std::string(reinterpret_cast<const char*>(sizes), 8) + lzf);
  const LidarSweep z = ReadPcdSweep(dir / "z.pcd");
  ASSERT_EQ(z.points, b.points);
  ASSERT_EQ(z.time_offset_ns, b.time_offset_ns);
  ASSERT_EQ(z.ring, b.ring);
  const LidarSweep z_pcl = ReadPcdSweepWithPcl(dir / "z.pcd");
  ASSERT_EQ(z_pcl.points, b.points);
  // A compressed size past the end, or an uncompressed size the header disagrees with.
  for (const auto& [name, compressed, uncompressed] :
       std::vector<std::tuple<std::string, uint32_t, uint32_t>>{
           {"z1.pcd", sizes[0] + 1, sizes[1]}, {"z2.pcd", sizes[0], sizes[1] - 2}}) {
    const uint32_t bad[2] = {compressed, uncompressed};
    WriteText(dir / name, header + "DATA binary_compressed\n" +
                              std::string(reinterpret_cast<const char*>(bad), 8) + lzf);
    EXPECT_THROW(ReadPcdSweep(dir / name), Error) << name;
  }
  // Truncated binary data is reported with the file's name.
  WriteText(dir / "c.pcd", header + "DATA binary\n" + binary.substr(0, binary.size() / 2));
  try {
    ReadPcdSweep(dir / "c.pcd");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("c.pcd"), std::string::npos) << error.what();
  }
}

TEST(PcdReader, BareCarriageReturnHeaderLinesAndBadHeaders) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "pcd_reader_headers";
  const std::string fields = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  // Lines of a bare CR before the header segfaulted PCL (fuzz finding); they are blank lines.
  WriteText(dir / "cr.pcd", "\r\n\r\n# .PCD v0.7\r\n" + fields +
                                "WIDTH 2\r\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n");
  const LidarSweep cr = ReadPcdSweep(dir / "cr.pcd");
  ASSERT_EQ(cr.points.size(), 2u);
  EXPECT_EQ(cr.points[1], Eigen::Vector3f(4, 5, 6));
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"no_data", fields + "WIDTH 2\nHEIGHT 1\nPOINTS 2\n"},
      {"points", fields + "WIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n4 5 6\n"},
      {"short_line", fields + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5\n"},
      {"not_a_number", fields + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 x\n"},
      {"too_few_lines", fields + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n"},
      {"huge", fields + "WIDTH 1000000000\nHEIGHT 1000\nPOINTS 1000000000000\nDATA ascii\n1 2 3\n"},
      {"control", fields + "WIDTH 2\x01\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n"},
      {"no_xyz",
       "FIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n"},
  };
  for (const auto& [name, text] : bad) {
    WriteText(dir / (name + ".pcd"), text);
    try {
      ReadPcdSweep(dir / (name + ".pcd"));
      ADD_FAILURE() << name << ": expected an error";
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find(name + ".pcd"), std::string::npos) << error.what();
    }
  }
}

}  // namespace
}  // namespace dnd

#include "ingest/pack/flo_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

fs::path TestDir() {
  fs::path dir = fs::path(DND_BINARY_DIR) / "ingest_flo_io_test";
  fs::create_directories(dir);
  return dir;
}

FlowField MakeField(int width, int height) {
  FlowField flow;
  flow.width = width;
  flow.height = height;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      flow.uv.push_back(0.25f * x - 1.5f);
      flow.uv.push_back(-0.125f * y + 0.01f * x);
    }
  }
  return flow;
}

// Returns the message of the dnd::Error `f` throws (fails the test when it does not throw).
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a dnd::Error";
  return "";
}

TEST(FloIoTest, RoundTripsInTheMiddleburyLayout) {
  const fs::path path = TestDir() / "round_trip.flo";
  FlowField flow = MakeField(3, 2);
  flow.uv[5] = 1e10f;  // Middlebury's unknown marker is kept as it is
  WriteFlo(path, flow);
  // The documented byte layout: "PIEH", width, height, then u, v of (0, 0), (1, 0), ...
  const std::string bytes = ReadFileToString(path);
  ASSERT_EQ(bytes.size(), 12u + 8u * 3u * 2u);
  EXPECT_EQ(bytes.substr(0, 4), "PIEH");
  EXPECT_EQ(bytes.substr(4, 4), std::string("\x03\x00\x00\x00", 4));
  EXPECT_EQ(bytes.substr(8, 4), std::string("\x02\x00\x00\x00", 4));
  EXPECT_EQ(bytes.substr(12, 4), std::string("\x00\x00\xc0\xbf", 4));  // u(0, 0) = -1.5f
  const FlowField back = ReadFlo(path);
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.height, 2);
  EXPECT_EQ(back.uv, flow.uv);
  EXPECT_EQ(back.u(2, 1), 0.25f * 2 - 1.5f);
  EXPECT_EQ(back.v(2, 1), flow.uv[2 * (1 * 3 + 2) + 1]);
  EXPECT_EQ(back.v(2, 0), 1e10f);
}

TEST(FloIoTest, RejectsABadTagNamingTheFile) {
  const fs::path path = TestDir() / "bad_tag.flo";
  WriteFlo(path, MakeField(4, 4));
  std::string bytes = ReadFileToString(path);
  bytes[3] = 'X';
  WriteFileAtomic(path, bytes);
  const std::string message = ErrorOf([&] { ReadFlo(path); });
  EXPECT_NE(message.find("bad_tag.flo"), std::string::npos) << message;
  EXPECT_NE(message.find("PIEH"), std::string::npos) << message;
}

TEST(FloIoTest, RejectsTruncatedAndOverlongFiles) {
  const fs::path path = TestDir() / "truncated.flo";
  WriteFlo(path, MakeField(5, 3));
  const std::string bytes = ReadFileToString(path);
  WriteFileAtomic(path, bytes.substr(0, bytes.size() - 4));
  std::string message = ErrorOf([&] { ReadFlo(path); });
  EXPECT_NE(message.find("truncated.flo"), std::string::npos) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  WriteFileAtomic(path, bytes.substr(0, 7));  // not even a header
  message = ErrorOf([&] { ReadFlo(path); });
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  WriteFileAtomic(path, bytes + "xxxx");
  message = ErrorOf([&] { ReadFlo(path); });
  EXPECT_NE(message.find("too long"), std::string::npos) << message;
}

TEST(FloIoTest, RejectsBadSizesAndMissingFiles) {
  const fs::path path = TestDir() / "bad_size.flo";
  WriteFlo(path, MakeField(2, 2));
  std::string bytes = ReadFileToString(path);
  bytes.replace(4, 4, std::string("\xff\xff\xff\xff", 4));  // width -1
  WriteFileAtomic(path, bytes);
  std::string message = ErrorOf([&] { ReadFlo(path); });
  EXPECT_NE(message.find("bad .flo size -1x2"), std::string::npos) << message;
  message = ErrorOf([&] { ReadFlo(TestDir() / "missing.flo"); });
  EXPECT_NE(message.find("missing.flo"), std::string::npos) << message;
  FlowField inconsistent = MakeField(2, 2);
  inconsistent.uv.pop_back();
  EXPECT_THROW(WriteFlo(TestDir() / "inconsistent.flo", inconsistent), Error);
  EXPECT_FALSE(fs::exists(TestDir() / "inconsistent.flo"));
}

}  // namespace
}  // namespace dnd

// Tests of sha256, json_writer, file_util and provenance.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "util/error.h"
#include "util/file_util.h"
#include "util/json_writer.h"
#include "util/provenance.h"
#include "util/sha256.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

TEST(Sha256, MatchesFipsVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(JsonWriter, EscapesAndSeparates) {
  JsonWriter json;
  json.BeginObject();
  json.Key("a\"b");
  json.String("line\nnext\x01");
  json.Key("list");
  json.BeginArray();
  json.Int(-3);
  json.Double(0.5);
  json.Double(NAN);
  json.Bool(true);
  json.Null();
  json.EndArray();
  json.EndObject();
  EXPECT_EQ(json.str(), "{\"a\\\"b\":\"line\\nnext\\u0001\",\"list\":[-3,0.5,null,true,null]}");
}

TEST(FileUtil, AtomicWriteLeavesNoTemporaryAndReplaces) {
  const fs::path dir = fs::temp_directory_path() / "dnd_file_util_test";
  fs::remove_all(dir);
  WriteFileAtomic(dir / "sub" / "a.txt", "one");
  WriteFileAtomic(dir / "sub" / "a.txt", "two\nthree");
  EXPECT_EQ(ReadFileToString(dir / "sub" / "a.txt"), "two\nthree");
  EXPECT_EQ(ReadLines(dir / "sub" / "a.txt"), (std::vector<std::string>{"two", "three"}));
  int count = 0;
  for (const auto& entry : fs::directory_iterator(dir / "sub")) {
    (void)entry;
    ++count;
  }
  EXPECT_EQ(count, 1);
  // A writer that fails leaves neither the target nor a temporary behind.
  EXPECT_THROW(WriteViaTemporary(dir / "sub" / "b.txt",
                                 [](const fs::path& tmp) {
                                   WriteFileAtomic(tmp, "partial");
                                   Fail("simulated crash");
                                 }),
               Error);
  EXPECT_FALSE(fs::exists(dir / "sub" / "b.txt"));
  count = 0;
  for (const auto& entry : fs::directory_iterator(dir / "sub")) {
    (void)entry;
    ++count;
  }
  EXPECT_EQ(count, 1);
  EXPECT_TRUE(IsFileNameSafe("cam0_000123"));
  EXPECT_FALSE(IsFileNameSafe("a/b"));
  EXPECT_FALSE(IsFileNameSafe(".."));
  fs::remove_all(dir);
}

TEST(Provenance, RecordsCommandOptionsAndHashes) {
  const char* argv[] = {"dnd", "synth", "--out", "a b"};
  SetProcessCommandLine(4, argv);
  const fs::path dir = fs::temp_directory_path() / "dnd_provenance_test";
  fs::create_directories(dir);
  WriteFileAtomic(dir / "input.txt", "abc");
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options["seed"] = "3";
  provenance.AddInputFile("input", dir / "input.txt");
  provenance.WriteToDirectory(dir);
  const std::string text = ReadFileToString(dir / kProvenanceFileName);
  EXPECT_NE(text.find("\"command_line\":\"dnd synth --out 'a b'\""), std::string::npos) << text;
  EXPECT_NE(text.find("ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"),
            std::string::npos);
  EXPECT_NE(text.find("\"seed\":\"3\""), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dnd

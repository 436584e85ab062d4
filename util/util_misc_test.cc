// Tests of sha256, json_fields, file_util and provenance.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "util/error.h"
#include "util/file_util.h"
#include "util/json_fields.h"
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

TEST(JsonFields, DumpsOneEscapedLineAndSurvivesBadUtf8) {
  nlohmann::ordered_json json;
  json["a\"b"] = "line\nnext\x01";
  json["list"] = {-3, 0.5, NAN, true, nullptr};
  json["path"] = std::string("caf\xe9");  // Latin-1, not UTF-8
  EXPECT_EQ(DumpJsonLine(json),
            "{\"a\\\"b\":\"line\\nnext\\u0001\",\"list\":[-3,0.5,null,true,null],"
            "\"path\":\"caf\xef\xbf\xbd\"}\n");
}

TEST(JsonFields, TypedFieldsNameTheFileAndTheField) {
  const nlohmann::json json = ParseJsonText(R"({"n": 3, "x": 2.5, "s": "t", "b": true})", "f.json");
  EXPECT_EQ(RequireInt(json, "n", "f.json"), 3);
  EXPECT_EQ(RequireDouble(json, "n", "f.json"), 3.0);
  EXPECT_EQ(RequireDouble(json, "x", "f.json"), 2.5);
  EXPECT_EQ(RequireString(json, "s", "f.json"), "t");
  EXPECT_TRUE(RequireBool(json, "b", "f.json"));
  auto message = [&](auto&& call) {
    try {
      call();
    } catch (const Error& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message([&] { RequireInt(json, "x", "f.json"); }),
            "f.json: field 'x' must be an integer");
  EXPECT_EQ(message([&] { RequireString(json, "missing", "f.json"); }),
            "f.json: missing field 'missing'");
  EXPECT_EQ(message([&] { RequireBool(json, "n", "f.json"); }),
            "f.json: field 'n' must be true or false");
  const std::string broken = message([] { ParseJsonText("{\"a\": [1, }", "g.json"); });
  EXPECT_EQ(broken.rfind("g.json: not valid JSON at byte ", 0), 0u) << broken;
  // Unpaired surrogates are refused rather than decoded into invalid UTF-8.
  EXPECT_THROW(ParseJsonText(R"({"a": "\ud800"})", "h.json"), Error);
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

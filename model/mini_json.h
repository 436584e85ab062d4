// A small JSON reader for model/, which may not depend on a JSON library: it reads the pack
// manifest (pack/pack_format.h) and a run's config.json (model/trainer.h). Writing uses
// util/json_writer.h.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace dnd {

// One parsed JSON value (a tree); numbers are kept as double.
struct MiniJson {
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };
  Type type = Type::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<MiniJson> array;
  std::vector<std::pair<std::string, MiniJson>> object;

  // Returns the member `key` of an object, or nullptr when absent (or not an object).
  const MiniJson* Find(const std::string& key) const;
  // Returns the member `key`; throws dnd::Error naming `source` and the key when absent.
  const MiniJson& At(const std::string& key, const std::string& source) const;
  // Returns the value as a string / number / integer / bool; throws dnd::Error naming `source`
  // and `what` when the type is wrong.
  const std::string& AsString(const std::string& source, const std::string& what) const;
  double AsDouble(const std::string& source, const std::string& what) const;
  int64_t AsInt(const std::string& source, const std::string& what) const;
  bool AsBool(const std::string& source, const std::string& what) const;
  // Returns true for a null value.
  bool IsNull() const { return type == Type::kNull; }
};

// Parses a complete JSON text; throws dnd::Error naming `source` and the byte offset of the
// first syntax error.
MiniJson ParseMiniJson(const std::string& text, const std::string& source);

}  // namespace dnd

// A minimal streaming JSON writer for libraries that may not depend on a JSON library
// (util and model build on the standard library alone).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace dnd {

// Builds a JSON text incrementally with correct commas and string escaping.
class JsonWriter {
 public:
  // Opens an object ({); inside an object, call Key() first.
  void BeginObject();
  // Closes the innermost object (}).
  void EndObject();
  // Opens an array ([).
  void BeginArray();
  // Closes the innermost array (]).
  void EndArray();
  // Writes an object key; the next call writes its value.
  void Key(const std::string& key);
  // Writes a string value.
  void String(const std::string& value);
  // Writes an integer value.
  void Int(int64_t value);
  // Writes a floating-point value with round-trip precision (NaN/inf become null).
  void Double(double value);
  // Writes true or false.
  void Bool(bool value);
  // Writes null.
  void Null();
  // Returns the text written so far.
  const std::string& str() const { return text_; }

  // Returns `value` as a quoted, escaped JSON string.
  static std::string Quote(const std::string& value);

 private:
  void BeforeValue();
  std::string text_;
  std::vector<bool> first_in_scope_;
  bool after_key_ = false;
};

}  // namespace dnd

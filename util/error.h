// Error type and helpers shared by every dnd library.
//
// Errors are exceptions whose message names the file, line or frame and what is
// wrong, e.g. "sensors.txt:12: expected 4 fields, got 3". The `dnd` command
// catches them and prints one line "error: <message>" with exit code 1.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace dnd {

// An error caused by bad input or a failed step; its message is user-facing.
class Error : public std::runtime_error {
 public:
  // Creates an error with a complete, user-facing message.
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Concatenates all arguments with operator<< into one string.
template <typename... Args>
std::string StrCat(Args&&... args) {
  std::ostringstream stream;
  (stream << ... << std::forward<Args>(args));
  return stream.str();
}

// Throws dnd::Error with the concatenation of all arguments as its message.
template <typename... Args>
[[noreturn]] void Fail(Args&&... args) {
  throw Error(StrCat(std::forward<Args>(args)...));
}

// Throws dnd::Error with the concatenated message when `condition` is false.
template <typename... Args>
void Check(bool condition, Args&&... args) {
  if (!condition) Fail(std::forward<Args>(args)...);
}

}  // namespace dnd

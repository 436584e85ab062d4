// Strict string parsing helpers used by every reader.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dnd {

// Returns `text` without leading and trailing whitespace (space, tab, CR, LF).
std::string_view Trim(std::string_view text);

// Splits `text` at every `delimiter`; fields are trimmed; empty fields are kept.
std::vector<std::string> SplitAndTrim(std::string_view text, char delimiter);

// Splits `text` at runs of whitespace; no empty fields are returned.
std::vector<std::string> SplitWhitespace(std::string_view text);

// Joins `parts` with `separator` between them.
std::string Join(const std::vector<std::string>& parts, std::string_view separator);

// Returns true when `text` begins with `prefix`.
bool StartsWith(std::string_view text, std::string_view prefix);

// Returns true when `text` ends with `suffix`.
bool EndsWith(std::string_view text, std::string_view suffix);

// Returns `text` in lower case (ASCII only).
std::string ToLower(std::string_view text);

// Parses a whole string (surrounding whitespace aside) as a base-10 int64 with an optional sign,
// independent of the locale (std::from_chars); nullopt on any stray character or overflow.
std::optional<int64_t> ParseInt64(std::string_view text);

// Parses a whole string (surrounding whitespace aside) as a decimal double, e.g. "-1.5e-3",
// independent of the locale (std::from_chars); nullopt on stray characters, "nan", "inf", hex
// and values out of double range (overflow, or underflow of a non-zero number to zero).
std::optional<double> ParseDouble(std::string_view text);

// Parses a decimal number of `unit_ns`-sized units (e.g. "1305031102.175304" seconds with
// unit_ns = 1e9) into integer nanoseconds exactly, without a floating-point round trip.
// Digits beyond nanosecond resolution must be zero. nullopt when malformed or out of range.
std::optional<int64_t> ParseDecimalToNanoseconds(std::string_view text, int64_t unit_ns);

// Formats integer nanoseconds as decimal seconds with exactly `decimals` digits (truncating).
std::string FormatNanosecondsAsSeconds(int64_t timestamp_ns, int decimals);

}  // namespace dnd

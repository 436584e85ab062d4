#include "util/string_util.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <system_error>
#include <limits>

namespace dnd {

namespace {
bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
}  // namespace

std::string_view Trim(std::string_view text) {
  size_t begin = 0;
  while (begin < text.size() && IsSpace(text[begin])) ++begin;
  size_t end = text.size();
  while (end > begin && IsSpace(text[end - 1])) --end;
  return text.substr(begin, end - begin);
}

std::vector<std::string> SplitAndTrim(std::string_view text, char delimiter) {
  std::vector<std::string> fields;
  size_t start = 0;
  while (true) {
    const size_t pos = text.find(delimiter, start);
    const std::string_view field =
        text.substr(start, pos == std::string_view::npos ? std::string_view::npos : pos - start);
    fields.emplace_back(Trim(field));
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return fields;
}

std::vector<std::string> SplitWhitespace(std::string_view text) {
  std::vector<std::string> fields;
  size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && IsSpace(text[i])) ++i;
    size_t j = i;
    while (j < text.size() && !IsSpace(text[j])) ++j;
    if (j > i) fields.emplace_back(text.substr(i, j - i));
    i = j;
  }
  return fields;
}

std::string Join(const std::vector<std::string>& parts, std::string_view separator) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) out += separator;
    out += parts[i];
  }
  return out;
}

bool StartsWith(std::string_view text, std::string_view prefix) {
  return text.size() >= prefix.size() && text.substr(0, prefix.size()) == prefix;
}

bool EndsWith(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

std::string ToLower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::optional<int64_t> ParseInt64(std::string_view text) {
  text = Trim(text);
  // from_chars takes no '+'; one is allowed before a digit, as strtoll allowed it.
  if (text.size() > 1 && text[0] == '+' && text[1] != '-') text.remove_prefix(1);
  int64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value, 10);
  if (text.empty() || error != std::errc() || stop != end) return std::nullopt;
  return value;
}

std::optional<double> ParseDouble(std::string_view text) {
  text = Trim(text);
  if (text.size() > 1 && text[0] == '+' && text[1] != '-') text.remove_prefix(1);
  // Only decimal numbers: from_chars would also take "nan", "inf" and "infinity".
  const size_t first = !text.empty() && text[0] == '-' ? 1 : 0;
  if (first >= text.size()) return std::nullopt;
  if (!std::isdigit(static_cast<unsigned char>(text[first])) && text[first] != '.') {
    return std::nullopt;
  }
  double value = 0;
  const char* end = text.data() + text.size();
  const auto [stop, error] =
      std::from_chars(text.data(), end, value, std::chars_format::general);
  if (error != std::errc() || stop != end) return std::nullopt;
  return value;
}

std::optional<int64_t> ParseDecimalToNanoseconds(std::string_view text, int64_t unit_ns) {
  text = Trim(text);
  if (text.empty() || unit_ns <= 0) return std::nullopt;
  bool negative = false;
  if (text[0] == '-' || text[0] == '+') {
    negative = text[0] == '-';
    text.remove_prefix(1);
  }
  const size_t dot = text.find('.');
  const std::string_view int_part = text.substr(0, dot);
  const std::string_view frac_part =
      dot == std::string_view::npos ? std::string_view() : text.substr(dot + 1);
  if (int_part.empty() && frac_part.empty()) return std::nullopt;
  for (char c : int_part) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
  }
  for (char c : frac_part) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
  }
  // Integer part times unit, with overflow checks.
  __int128 total = 0;
  for (char c : int_part) {
    total = total * 10 + (c - '0');
    if (total > std::numeric_limits<int64_t>::max()) return std::nullopt;
  }
  total *= unit_ns;
  // Fractional part: digit k (1-based) is worth unit_ns / 10^k; must be integral.
  __int128 scale = unit_ns;
  for (char c : frac_part) {
    const int digit = c - '0';
    if (scale % 10 != 0) {
      if (digit != 0) return std::nullopt;
      scale = 0;
      continue;
    }
    scale /= 10;
    total += static_cast<__int128>(digit) * scale;
  }
  if (total > std::numeric_limits<int64_t>::max()) return std::nullopt;
  const int64_t value = static_cast<int64_t>(total);
  return negative ? -value : value;
}

std::string FormatNanosecondsAsSeconds(int64_t timestamp_ns, int decimals) {
  const bool negative = timestamp_ns < 0;
  const uint64_t abs_ns = negative ? static_cast<uint64_t>(-(timestamp_ns + 1)) + 1
                                   : static_cast<uint64_t>(timestamp_ns);
  std::string out = negative ? "-" : "";
  out += std::to_string(abs_ns / 1000000000ULL);
  if (decimals > 0) {
    std::string frac = std::to_string(abs_ns % 1000000000ULL);
    frac.insert(0, 9 - frac.size(), '0');
    out += "." + frac.substr(0, static_cast<size_t>(std::min(decimals, 9)));
  }
  return out;
}

}  // namespace dnd

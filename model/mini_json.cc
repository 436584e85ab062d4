#include "model/mini_json.h"

#include <cctype>
#include <cmath>
#include <cstdlib>

#include "util/error.h"

namespace dnd {
namespace {

class Parser {
 public:
  Parser(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  MiniJson ParseDocument() {
    MiniJson value = ParseValue(0);
    SkipSpace();
    if (pos_ != text_.size()) Error("trailing characters after the JSON value");
    return value;
  }

 private:
  [[noreturn]] void Error(const std::string& what) const {
    Fail(source_, ": invalid JSON at byte ", pos_, ": ", what);
  }
  void SkipSpace() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\n' ||
                                   text_[pos_] == '\r' || text_[pos_] == '\t')) {
      ++pos_;
    }
  }
  bool Consume(const char* word) {
    size_t n = 0;
    while (word[n] != '\0') ++n;
    if (text_.compare(pos_, n, word) != 0) return false;
    pos_ += n;
    return true;
  }
  MiniJson ParseValue(int depth) {
    if (depth > 64) Error("nesting deeper than 64");
    SkipSpace();
    if (pos_ >= text_.size()) Error("unexpected end of text");
    MiniJson value;
    const char c = text_[pos_];
    if (c == '{') {
      value.type = MiniJson::Type::kObject;
      ++pos_;
      SkipSpace();
      if (pos_ < text_.size() && text_[pos_] == '}') {
        ++pos_;
        return value;
      }
      while (true) {
        SkipSpace();
        if (pos_ >= text_.size() || text_[pos_] != '"') Error("expected a string key");
        std::string key = ParseString();
        SkipSpace();
        if (pos_ >= text_.size() || text_[pos_] != ':') Error("expected ':'");
        ++pos_;
        value.object.emplace_back(std::move(key), ParseValue(depth + 1));
        SkipSpace();
        if (pos_ < text_.size() && text_[pos_] == ',') {
          ++pos_;
          continue;
        }
        if (pos_ < text_.size() && text_[pos_] == '}') {
          ++pos_;
          return value;
        }
        Error("expected ',' or '}'");
      }
    }
    if (c == '[') {
      value.type = MiniJson::Type::kArray;
      ++pos_;
      SkipSpace();
      if (pos_ < text_.size() && text_[pos_] == ']') {
        ++pos_;
        return value;
      }
      while (true) {
        value.array.push_back(ParseValue(depth + 1));
        SkipSpace();
        if (pos_ < text_.size() && text_[pos_] == ',') {
          ++pos_;
          continue;
        }
        if (pos_ < text_.size() && text_[pos_] == ']') {
          ++pos_;
          return value;
        }
        Error("expected ',' or ']'");
      }
    }
    if (c == '"') {
      value.type = MiniJson::Type::kString;
      value.string = ParseString();
      return value;
    }
    if (Consume("true")) {
      value.type = MiniJson::Type::kBool;
      value.boolean = true;
      return value;
    }
    if (Consume("false")) {
      value.type = MiniJson::Type::kBool;
      return value;
    }
    if (Consume("null")) return value;
    if (c == '-' || (c >= '0' && c <= '9')) {
      const size_t start = pos_;
      while (pos_ < text_.size() &&
             (std::isdigit(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '-' ||
              text_[pos_] == '+' || text_[pos_] == '.' || text_[pos_] == 'e' ||
              text_[pos_] == 'E')) {
        ++pos_;
      }
      const std::string number = text_.substr(start, pos_ - start);
      char* end = nullptr;
      value.type = MiniJson::Type::kNumber;
      value.number = std::strtod(number.c_str(), &end);
      if (end != number.c_str() + number.size()) {
        pos_ = start;
        Error("malformed number '" + number + "'");
      }
      return value;
    }
    Error(std::string("unexpected character '") + c + "'");
  }
  std::string ParseString() {
    ++pos_;  // opening quote
    std::string out;
    while (true) {
      if (pos_ >= text_.size()) Error("unterminated string");
      const char c = text_[pos_++];
      if (c == '"') return out;
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= text_.size()) Error("unterminated escape");
      const char e = text_[pos_++];
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          if (pos_ + 4 > text_.size()) Error("short \\u escape");
          const unsigned code =
              static_cast<unsigned>(std::strtoul(text_.substr(pos_, 4).c_str(), nullptr, 16));
          pos_ += 4;
          // Basic multilingual plane only (enough for ids and paths), encoded as UTF-8.
          if (code < 0x80) {
            out += static_cast<char>(code);
          } else if (code < 0x800) {
            out += static_cast<char>(0xC0 | (code >> 6));
            out += static_cast<char>(0x80 | (code & 0x3F));
          } else {
            out += static_cast<char>(0xE0 | (code >> 12));
            out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
            out += static_cast<char>(0x80 | (code & 0x3F));
          }
          break;
        }
        default:
          Error(std::string("unknown escape \\") + e);
      }
    }
  }

  const std::string& text_;
  const std::string& source_;
  size_t pos_ = 0;
};

}  // namespace

const MiniJson* MiniJson::Find(const std::string& key) const {
  if (type != Type::kObject) return nullptr;
  for (const auto& [name, value] : object) {
    if (name == key) return &value;
  }
  return nullptr;
}

const MiniJson& MiniJson::At(const std::string& key, const std::string& source) const {
  const MiniJson* value = Find(key);
  if (value == nullptr) Fail(source, ": missing field '", key, "'");
  return *value;
}

const std::string& MiniJson::AsString(const std::string& source, const std::string& what) const {
  Check(type == Type::kString, source, ": field '", what, "' must be a string");
  return string;
}

double MiniJson::AsDouble(const std::string& source, const std::string& what) const {
  Check(type == Type::kNumber, source, ": field '", what, "' must be a number");
  return number;
}

int64_t MiniJson::AsInt(const std::string& source, const std::string& what) const {
  Check(type == Type::kNumber && std::floor(number) == number && std::fabs(number) < 9.0e15, source,
        ": field '", what, "' must be an integer");
  return static_cast<int64_t>(number);
}

bool MiniJson::AsBool(const std::string& source, const std::string& what) const {
  Check(type == Type::kBool, source, ": field '", what, "' must be true or false");
  return boolean;
}

MiniJson ParseMiniJson(const std::string& text, const std::string& source) {
  return Parser(text, source).ParseDocument();
}

}  // namespace dnd

// Typed access to the fields of a parsed JSON object (nlohmann-json, the project's one JSON
// library), with errors that name the file and the field, for every reader of dnd's own JSON
// files (split.json, pack manifests, a run's config.json, pred.json).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace dnd {

// Parses a complete JSON text; throws dnd::Error naming `source` and the byte offset of the
// first syntax error.
nlohmann::json ParseJsonText(const std::string& text, const std::string& source);

// Returns the member `key` of `object`; throws dnd::Error naming `source` and the key when
// `object` is not an object or has no such member.
const nlohmann::json& RequireField(const nlohmann::json& object, const std::string& key,
                                   const std::string& source);

// Returns the member `key` as a string / integer / number / bool; throws dnd::Error naming
// `source` and the key when it is missing or of another type (a number with a fraction is not
// an integer; an integer is a number).
std::string RequireString(const nlohmann::json& object, const std::string& key,
                          const std::string& source);
int64_t RequireInt(const nlohmann::json& object, const std::string& key, const std::string& source);
double RequireDouble(const nlohmann::json& object, const std::string& key,
                     const std::string& source);
bool RequireBool(const nlohmann::json& object, const std::string& key, const std::string& source);

// Returns `json` as one line of compact JSON and a newline, keys in the order they were set.
// Bytes that are not UTF-8 (a path or frame id from another tool) become U+FFFD instead of
// throwing; control characters are escaped.
std::string DumpJsonLine(const nlohmann::ordered_json& json);

// Returns `value` as a number; throws dnd::Error naming `source` and `what` otherwise.
double JsonToDouble(const nlohmann::json& value, const std::string& source, const std::string& what);

}  // namespace dnd

#include "util/json_fields.h"

#include "util/error.h"

namespace dnd {

nlohmann::json ParseJsonText(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& error) {
    Fail(source, ": not valid JSON at byte ", error.byte, " (", error.what(), ")");
  } catch (const nlohmann::json::exception& error) {
    // E.g. out_of_range 406: a number too large for a double (1e99999).
    Fail(source, ": not valid JSON (", error.what(), ")");
  }
}

const nlohmann::json& RequireField(const nlohmann::json& object, const std::string& key,
                                   const std::string& source) {
  Check(object.is_object(), source, ": expected a JSON object holding '", key, "'");
  const auto it = object.find(key);
  Check(it != object.end(), source, ": missing field '", key, "'");
  return *it;
}

std::string RequireString(const nlohmann::json& object, const std::string& key,
                          const std::string& source) {
  const nlohmann::json& value = RequireField(object, key, source);
  Check(value.is_string(), source, ": field '", key, "' must be a string");
  return value.get<std::string>();
}

int64_t RequireInt(const nlohmann::json& object, const std::string& key,
                   const std::string& source) {
  const nlohmann::json& value = RequireField(object, key, source);
  if (value.is_number_integer()) return value.get<int64_t>();
  Fail(source, ": field '", key, "' must be an integer");
}

double RequireDouble(const nlohmann::json& object, const std::string& key,
                     const std::string& source) {
  return JsonToDouble(RequireField(object, key, source), source, key);
}

bool RequireBool(const nlohmann::json& object, const std::string& key, const std::string& source) {
  const nlohmann::json& value = RequireField(object, key, source);
  Check(value.is_boolean(), source, ": field '", key, "' must be true or false");
  return value.get<bool>();
}

std::string DumpJsonLine(const nlohmann::ordered_json& json) {
  return json.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

double JsonToDouble(const nlohmann::json& value, const std::string& source,
                    const std::string& what) {
  Check(value.is_number(), source, ": field '", what, "' must be a number");
  return value.get<double>();
}

}  // namespace dnd

#pragma once
// Configuration is data: every config struct has its defaults in its own definition and is read from
// JSON through a ConfigReader, which validates types and ranges and names the offending field.

#include <cstdint>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pickahead {

class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Reads fields of one JSON object; `path` is the dotted name of the object for error messages
// (e.g. "sim.camera"). Fields that are absent keep the value they already have (the default).
class ConfigReader {
 public:
  ConfigReader(const nlohmann::json& object, std::string path);

  void read(const char* field, double& value, double min, double max);
  void read(const char* field, int& value, int min, int max);
  void read(const char* field, std::uint64_t& value, std::uint64_t min, std::uint64_t max);  // e.g. seeds
  void read(const char* field, bool& value);
  void read(const char* field, std::string& value);
  // An enum field by name: `to_string(value)` is the default, `from_string` (which throws
  // std::invalid_argument for an unknown name) reads it; an unknown name is a ConfigError naming the field.
  template <typename Enum, typename FromString>
  void read_named(const char* field, Enum& value, FromString&& from_string) {
    std::string name = to_string(value);
    read(field, name);
    try {
      value = from_string(name);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(field_path(field) + ": " + e.what());
    }
  }
  // A list of strings.
  void read(const char* field, std::vector<std::string>& value);
  // A field that holds a nested object, read by `read_object`.
  void read_object(const char* field, const std::function<void(ConfigReader&)>& read_object);
  // A field that holds a list of objects: `read_element` reads each in turn (errors name "field[k]");
  // false when the field is absent.
  bool read_list(const char* field, const std::function<void(ConfigReader&)>& read_element);
  // Whether the object has the field (without reading it).
  bool has(const char* field) const { return object_.contains(field); }
  // Throws for any field in the object that was not read: catches typos such as "pixel_densty".
  void reject_unknown_fields() const;

  std::string field_path(const char* field) const;

 private:
  const nlohmann::json* find(const char* field);
  const nlohmann::json& object_;
  std::string path_;
  std::set<std::string> read_fields_;
};

// `config` with the fields of a JSON object read by config.read(reader) (absent fields keep their
// values); unknown fields throw ConfigError naming the path.
template <typename Config>
Config read_config(const nlohmann::json& json, const std::string& path, Config config = {}) {
  ConfigReader reader(json, path);
  config.read(reader);
  reader.reject_unknown_fields();
  return config;
}

// Parses JSON text, throwing ConfigError with `source` (e.g. a file name) and the parser's message.
nlohmann::json parse_json(const std::string& text, const std::string& source);
nlohmann::json read_json_file(const std::string& path);

}  // namespace pickahead

#include "pickahead/core/config.hpp"

#include <fstream>
#include <sstream>

namespace pickahead {

ConfigReader::ConfigReader(const nlohmann::json& object, std::string path) : object_(object), path_(std::move(path)) {
  if (!object_.is_object()) {
    throw ConfigError("config " + (path_.empty() ? std::string("(root)") : path_) + " must be a JSON object, got " +
                      object_.dump());
  }
}

std::string ConfigReader::field_path(const char* field) const {
  return path_.empty() ? std::string(field) : path_ + "." + field;
}

const nlohmann::json* ConfigReader::find(const char* field) {
  read_fields_.insert(field);
  const auto it = object_.find(field);
  return it == object_.end() ? nullptr : &*it;
}

void ConfigReader::read(const char* field, double& value, double min, double max) {
  const auto* json = find(field);
  if (json == nullptr) return;
  if (!json->is_number()) throw ConfigError(field_path(field) + " must be a number, got " + json->dump());
  const double v = json->get<double>();
  if (!(v >= min && v <= max)) {
    throw ConfigError(field_path(field) + " = " + json->dump() + " is outside [" + std::to_string(min) + ", " +
                      std::to_string(max) + "]");
  }
  value = v;
}

void ConfigReader::read(const char* field, int& value, int min, int max) {
  const auto* json = find(field);
  if (json == nullptr) return;
  if (!json->is_number_integer()) throw ConfigError(field_path(field) + " must be an integer, got " + json->dump());
  const auto v = json->get<long long>();
  if (v < min || v > max) {
    throw ConfigError(field_path(field) + " = " + json->dump() + " is outside [" + std::to_string(min) + ", " +
                      std::to_string(max) + "]");
  }
  value = static_cast<int>(v);
}

void ConfigReader::read(const char* field, std::uint64_t& value, std::uint64_t min, std::uint64_t max) {
  const auto* json = find(field);
  if (json == nullptr) return;
  if (!json->is_number_integer()) throw ConfigError(field_path(field) + " must be an integer, got " + json->dump());
  // JSON text parses non-negative integers as unsigned; a signed one here is negative or came from code.
  const bool negative = !json->is_number_unsigned() && json->get<long long>() < 0;
  const auto v = negative ? std::uint64_t{0} : json->get<std::uint64_t>();
  if (negative || v < min || v > max) {
    throw ConfigError(field_path(field) + " = " + json->dump() + " is outside [" + std::to_string(min) + ", " +
                      std::to_string(max) + "]");
  }
  value = v;
}

void ConfigReader::read(const char* field, bool& value) {
  const auto* json = find(field);
  if (json == nullptr) return;
  if (!json->is_boolean()) throw ConfigError(field_path(field) + " must be true or false, got " + json->dump());
  value = json->get<bool>();
}

void ConfigReader::read(const char* field, std::string& value) {
  const auto* json = find(field);
  if (json == nullptr) return;
  if (!json->is_string()) throw ConfigError(field_path(field) + " must be a string, got " + json->dump());
  value = json->get<std::string>();
}

void ConfigReader::read(const char* field, std::vector<std::string>& value) {
  const auto* json = find(field);
  if (json == nullptr) return;
  if (!json->is_array()) throw ConfigError(field_path(field) + " must be a list of strings, got " + json->dump());
  std::vector<std::string> items;
  for (std::size_t k = 0; k < json->size(); ++k) {
    const nlohmann::json& item = (*json)[k];
    if (!item.is_string()) {
      throw ConfigError(field_path(field) + "[" + std::to_string(k) + "] must be a string, got " + item.dump());
    }
    items.push_back(item.get<std::string>());
  }
  value = std::move(items);
}

bool ConfigReader::read_list(const char* field, const std::function<void(ConfigReader&)>& read_element) {
  const auto* json = find(field);
  if (json == nullptr) return false;
  if (!json->is_array()) throw ConfigError(field_path(field) + " must be a list of objects, got " + json->dump());
  for (std::size_t k = 0; k < json->size(); ++k) {
    ConfigReader element((*json)[k], field_path(field) + "[" + std::to_string(k) + "]");
    read_element(element);
    element.reject_unknown_fields();
  }
  return true;
}

void ConfigReader::read_object(const char* field, const std::function<void(ConfigReader&)>& read_object) {
  const auto* json = find(field);
  if (json == nullptr) return;
  ConfigReader nested(*json, field_path(field));
  read_object(nested);
  nested.reject_unknown_fields();
}

void ConfigReader::reject_unknown_fields() const {
  for (const auto& [key, unused] : object_.items()) {
    if (!read_fields_.contains(key)) throw ConfigError("unknown config field " + field_path(key.c_str()));
  }
}

nlohmann::json parse_json(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw ConfigError(source + ": invalid JSON: " + e.what());
  }
}

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw ConfigError("cannot open config file '" + path + "'");
  std::stringstream buffer;
  buffer << file.rdbuf();
  return parse_json(buffer.str(), path);
}

}  // namespace pickahead

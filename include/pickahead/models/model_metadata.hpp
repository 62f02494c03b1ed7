#pragma once
// What every saved model (M or T) carries besides its weights: where it came from and its config.
// LibTorch-free; the file format is src/models/model_archive.hpp.

#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pickahead {

// Where a saved model came from.
struct ModelProvenance {
  std::string dataset_id;        // the dataset the model was trained on (path or name)
  std::string training_command;  // the command line that trained it
  std::string git_revision;      // revision of the code that trained it
  std::string created_at;        // ISO 8601 UTC; filled in by save when empty
  nlohmann::json extra = nlohmann::json::object();  // free-form (training statistics, ...)

  void write_to(nlohmann::json& json) const;
  // Absent fields stay empty; throws nlohmann::json exceptions for fields of the wrong type.
  void read_from(const nlohmann::json& json);
};

// Human-readable differences of two JSON objects, nested fields compared one by one, e.g.
// "conv_channels.conv3: expected 48, found 8"; empty when equal.
std::vector<std::string> json_differences(const nlohmann::json& expected, const nlohmann::json& found);
// The differences of two configs (anything with to_json), so that every field, present and future, counts.
template <typename Config>
std::vector<std::string> config_differences(const Config& expected, const Config& found) {
  return json_differences(expected.to_json(), found.to_json());
}
// "a; b; c"
std::string join_differences(const std::vector<std::string>& differences);

// Stored with every saved model: {"config": {...}, "dataset_id": ..., ...}. Config has to_json and a
// static from_json that throws for bad fields.
template <typename Config>
struct SavedModelMetadata : ModelProvenance {
  Config config;

  nlohmann::json to_json() const {
    nlohmann::json json{{"config", config.to_json()}};
    write_to(json);
    return json;
  }
  // Throws std::runtime_error naming `source` (e.g. the file) when fields are missing or malformed.
  static SavedModelMetadata from_json(const nlohmann::json& json, const std::string& source) {
    if (!json.is_object() || !json.contains("config")) {
      throw std::runtime_error(source + ": model metadata has no \"config\" object");
    }
    SavedModelMetadata metadata;
    try {
      metadata.config = Config::from_json(json.at("config"));
      metadata.read_from(json);
    } catch (const std::exception& e) {
      throw std::runtime_error(source + ": malformed model metadata: " + e.what());
    }
    return metadata;
  }
};

}  // namespace pickahead

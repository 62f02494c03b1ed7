#include "pickahead/models/model_metadata.hpp"

#include <algorithm>

namespace pickahead {

void ModelProvenance::write_to(nlohmann::json& json) const {
  json["dataset_id"] = dataset_id;
  json["training_command"] = training_command;
  json["git_revision"] = git_revision;
  json["created_at"] = created_at;
  json["extra"] = extra;
}

void ModelProvenance::read_from(const nlohmann::json& json) {
  const auto string_field = [&](const char* field, std::string& value) {
    if (json.contains(field)) value = json.at(field).get<std::string>();
  };
  string_field("dataset_id", dataset_id);
  string_field("training_command", training_command);
  string_field("git_revision", git_revision);
  string_field("created_at", created_at);
  if (json.contains("extra")) extra = json.at("extra");
}

std::vector<std::string> json_differences(const nlohmann::json& expected, const nlohmann::json& found) {
  std::vector<std::string> differences;
  const nlohmann::json a = expected.flatten();
  const nlohmann::json b = found.flatten();
  for (const auto& [key, value] : a.items()) {
    std::string dotted = key.substr(1);  // "/conv_channels/conv3" -> "conv_channels.conv3"
    std::replace(dotted.begin(), dotted.end(), '/', '.');
    if (!b.contains(key)) {
      differences.push_back(dotted + ": expected " + value.dump() + ", missing");
    } else if (b.at(key) != value) {
      differences.push_back(dotted + ": expected " + value.dump() + ", found " + b.at(key).dump());
    }
  }
  return differences;
}

std::string join_differences(const std::vector<std::string>& differences) {
  std::string text;
  for (const auto& d : differences) text += (text.empty() ? "" : "; ") + d;
  return text;
}

}  // namespace pickahead

#pragma once
// Command-line options for config fields, generated from the fields' schema: the option's check is the
// field's range or choices and its help the field's comment, so an option and the config file it stands
// for accept the same values. The values given are collected as a JSON object and read over the config
// (defaults, then a file, then the command line) by the same schema.

#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/config_schema.hpp"

namespace pickahead::cli {

class ConfigOptions {
 public:
  // `defaults`: the JSON of the default config, shown in --help.
  ConfigOptions(std::vector<FieldInfo> fields, nlohmann::json defaults)
      : fields_(std::move(fields)), defaults_(std::move(defaults)) {}
  template <typename Config>
  explicit ConfigOptions(const ConfigSchema<Config>& schema) : ConfigOptions(schema.fields(), schema.to_json(Config{})) {}

  // `option` (e.g. "--alpha") for the field at the dotted name `field`; `help` replaces the field's comment.
  // Booleans take a value (true/false); a list of strings takes several. An optional field is set when
  // given. `app` may be a CLI11 option group.
  CLI::Option* add(CLI::App& app, std::string_view field, const std::string& option, std::string help = {});
  // A flag that sets the boolean field to `value` (e.g. --inline-training: background_training false).
  CLI::Option* add_flag(CLI::App& app, std::string_view field, const std::string& flag, bool value, const std::string& help);

  // {field: value} of the options given, nested by dotted names; empty when none was given.
  const nlohmann::json& given() const { return *given_; }
  bool was_given(std::string_view field) const;

  // `config` with the options given read over it (validated by the schema, errors naming `source`).
  template <typename Config>
  Config apply(const ConfigSchema<Config>& schema, Config config, const std::string& source = "command line") const {
    if (given_->empty()) return config;
    ConfigReader reader(*given_, source);
    schema.read(reader, config);
    reader.reject_unknown_fields();
    return config;
  }

 private:
  std::vector<FieldInfo> fields_;
  nlohmann::json defaults_;
  std::shared_ptr<nlohmann::json> given_ = std::make_shared<nlohmann::json>(nlohmann::json::object());
};

// The range of a config field (dotted name) as a CLI check. Throws std::out_of_range for a field without a range.
CLI::Validator field_range(const std::vector<FieldInfo>& fields, std::string_view name);
template <typename Config>
CLI::Validator field_range(const ConfigSchema<Config>& schema, std::string_view name) {
  return field_range(schema.fields(), name);
}

}  // namespace pickahead::cli

#pragma once
// The JSON members of a config described by its `static schema()` (config_schema.hpp), written once:
//
//   struct TrainingConfig : SchemaJson<TrainingConfig> {
//     int batch_size = 64;
//     static const ConfigSchema<TrainingConfig>& schema();
//   };

#include <nlohmann/json.hpp>

#include "pickahead/core/config_schema.hpp"

namespace pickahead {

template <typename Config>
struct SchemaJson {
  // The fields present in the reader's object; absent ones keep their values.
  void read(ConfigReader& reader) { Config::schema().read(reader, static_cast<Config&>(*this)); }
  nlohmann::json to_json() const { return Config::schema().to_json(static_cast<const Config&>(*this)); }
};

}  // namespace pickahead

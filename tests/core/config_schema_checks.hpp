#pragma once
// What every ConfigSchema must satisfy, for the tests of the modules that describe their configs: the
// JSON of a config reads back to the same JSON, and every numeric field accepts its bounds and refuses
// the values just outside them with an error that names the field's path.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "pickahead/core/config_schema.hpp"

namespace pickahead::test {

namespace detail {

struct Probe {
  nlohmann::json value;
  bool inside = true;
};

inline std::vector<Probe> probes(const FieldInfo& field) {
  std::vector<Probe> out;
  if (const auto* r = std::get_if<FieldRange<int>>(&field.range)) {
    out = {{r->min, true}, {r->max, true}};
    if (r->min > std::numeric_limits<int>::min()) out.push_back({r->min - 1, false});
    if (r->max < std::numeric_limits<int>::max()) out.push_back({r->max + 1, false});
  } else if (const auto* r = std::get_if<FieldRange<double>>(&field.range)) {
    constexpr double infinity = std::numeric_limits<double>::infinity();
    out = {{r->min, true}, {r->max, true}, {std::nextafter(r->min, -infinity), false},
           {std::nextafter(r->max, infinity), false}};
  } else if (const auto* r = std::get_if<FieldRange<std::uint64_t>>(&field.range)) {
    out = {{r->min, true}, {r->max, true}};
    out.push_back(r->min > 0 ? Probe{r->min - 1, false} : Probe{-1, false});
    if (r->max < std::numeric_limits<std::uint64_t>::max()) out.push_back({r->max + 1, false});
  }
  return out;
}

inline void collect(const std::vector<FieldInfo>& fields, const std::string& prefix,
                    std::vector<std::pair<std::string, const FieldInfo*>>& out) {
  for (const FieldInfo& field : fields) {
    if (field.type == FieldType::object) {
      collect(field.nested, prefix + field.name + ".", out);
    } else {
      out.emplace_back(prefix + field.name, &field);
    }
  }
}

}  // namespace detail

template <typename Config>
void expect_consistent_schema(const ConfigSchema<Config>& schema, const Config& config, const std::string& path) {
  const nlohmann::json written = schema.to_json(config);
  EXPECT_EQ(schema.to_json(schema.from_json(nlohmann::json::parse(written.dump()), path)), written) << path;

  const std::vector<FieldInfo> fields = schema.fields();
  std::vector<std::pair<std::string, const FieldInfo*>> flat;
  detail::collect(fields, "", flat);
  for (const auto& [dotted, field] : flat) {
    std::string pointer = "/" + dotted;
    for (char& c : pointer) c = c == '.' ? '/' : c;
    for (const detail::Probe& probe : detail::probes(*field)) {
      nlohmann::json json = written;
      json[nlohmann::json::json_pointer(pointer)] = probe.value;
      const std::string what = path + "." + dotted + " = " + probe.value.dump();
      if (probe.inside) {
        EXPECT_NO_THROW(schema.from_json(json, path)) << what;
        continue;
      }
      try {
        schema.from_json(json, path);
        ADD_FAILURE() << what << " was accepted";
      } catch (const ConfigError& error) {
        EXPECT_NE(std::string(error.what()).find(path + "." + dotted + " = "), std::string::npos) << error.what();
      }
    }
  }
}

}  // namespace pickahead::test

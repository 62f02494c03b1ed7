#pragma once
// Each config field described once (JSON name, member, range, comment). Reading (through ConfigReader,
// with its errors that name the field path), writing (to_json), validation of values set in code and the
// ranges that command-line options check all come from that one description, so they cannot disagree.
// Defaults stay in the struct's member initialisers.
//
//   const ConfigSchema<TrainingConfig>& schema() {
//     static const auto schema = ConfigSchema<TrainingConfig>()
//         .field("batch_size", &TrainingConfig::batch_size, 1, 4096, "samples per optimizer step")
//         .field("augment", &TrainingConfig::augment, "mirror images of the windows");
//     return schema;
//   }
//
// A member may also be given as a callable that returns a reference to it, for both a const and a
// non-const config (e.g. [](auto& c) -> auto& { return c.channels[2]; }).
//
// Beyond single values: optional numbers (std::optional, absent means unset), lists of strings and
// lists of objects, each element read by its own schema (errors name "scenes[1].count").

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/config.hpp"
#include "pickahead/core/named_values.hpp"

namespace pickahead {

// Inclusive bounds; NaN is outside.
template <typename T>
struct FieldRange {
  T min{};
  T max{};
  bool contains(T value) const { return value >= min && value <= max; }
};

enum class FieldType { integer, unsigned_integer, number, boolean, text, choice, object, text_list, object_list };
std::string_view to_string(FieldType type);

// What a field is, independent of the struct that holds it.
struct FieldInfo {
  std::string name;
  FieldType type = FieldType::number;
  std::variant<std::monostate, FieldRange<int>, FieldRange<std::uint64_t>, FieldRange<double>> range;
  std::vector<std::string> choices;  // FieldType::choice: the accepted names
  std::string comment;
  std::vector<FieldInfo> nested;     // FieldType::object: its fields; FieldType::object_list: an element's
  bool optional = false;             // absent means off (ConfigSchema::threshold, ConfigSchema::optional)
  nlohmann::json element_defaults = nullptr;  // FieldType::object_list: the JSON of a default element
};

// The field at a dotted path ("conv_channels.conv3") among `fields`; throws std::out_of_range naming it.
const FieldInfo& find_field(const std::vector<FieldInfo>& fields, std::string_view dotted_name);
// One entry per field (nested fields with dotted names): name, type, min, max, choices, default (from
// `defaults`, the JSON of a default-constructed config) and comment, e.g. for generating docs.
nlohmann::json describe_fields(const std::vector<FieldInfo>& fields, const nlohmann::json& defaults);

template <typename Config>
class ConfigSchema {
  template <typename Member>
  using member_type = std::remove_cvref_t<std::invoke_result_t<Member, Config&>>;

 public:
  // A number: int, std::uint64_t or double, within [min, max].
  template <typename Member, typename T = member_type<Member>>
  ConfigSchema& field(std::string name, Member member, std::type_identity_t<T> min, std::type_identity_t<T> max,
                      std::string comment) {
    static_assert(std::is_same_v<T, int> || std::is_same_v<T, std::uint64_t> || std::is_same_v<T, double>,
                  "numeric config fields are int, std::uint64_t or double");
    FieldInfo info{std::move(name), numeric_type<T>(), FieldRange<T>{min, max}, {}, std::move(comment), {}};
    add(std::move(info), [member, min, max](ConfigReader& reader, const char* key, Config& config) {
      reader.read(key, access(member, config), min, max);
    }, member);
    return *this;
  }

  // A bool or a string.
  template <typename Member, typename T = member_type<Member>>
  ConfigSchema& field(std::string name, Member member, std::string comment) {
    static_assert(std::is_same_v<T, bool> || std::is_same_v<T, std::string>,
                  "config fields without a range are bool or std::string");
    const FieldType type = std::is_same_v<T, bool> ? FieldType::boolean : FieldType::text;
    add(FieldInfo{std::move(name), type, {}, {}, std::move(comment), {}},
        [member](ConfigReader& reader, const char* key, Config& config) { reader.read(key, access(member, config)); },
        member);
    return *this;
  }

  // An enum written as one of its names (named_values.hpp); `names` must outlive the schema (a static).
  // Aliases are read too; the canonical name is written.
  template <typename Member, typename T = member_type<Member>>
  ConfigSchema& choice(std::string name, Member member, const NamedValues<T>& names, std::string comment) {
    FieldInfo info{std::move(name), FieldType::choice, {}, names.names(), std::move(comment), {}};
    fields_.push_back({std::move(info),
                       [member, &names](ConfigReader& reader, const char* key, Config& config) {
                         T& value = access(member, config);
                         std::string text = names.name(value);
                         reader.read(key, text);
                         if (!names.contains(text)) {
                           throw ConfigError(reader.field_path(key) + " = \"" + text + "\" is not one of " +
                                             names.listed());
                         }
                         value = names.parse(text);
                       },
                       [member, &names](const Config& config) -> nlohmann::json {
                         return names.name(access(member, config));
                       }});
    return *this;
  }

  // A threshold that is off (infinite) unless given: read within [min, max] when present, left as it is
  // when absent, and written only while finite.
  template <typename Member>
  ConfigSchema& threshold(std::string name, Member member, double min, double max, std::string comment) {
    static_assert(std::is_same_v<member_type<Member>, double>, "a threshold is a double");
    FieldInfo info{std::move(name), FieldType::number, FieldRange<double>{min, max}, {}, std::move(comment), {}};
    info.optional = true;
    fields_.push_back({std::move(info),
                       [member, min, max](ConfigReader& reader, const char* key, Config& config) {
                         double& value = access(member, config);
                         if (!reader.has(key)) return;
                         reader.read(key, value, min, max);
                       },
                       [member](const Config& config) -> nlohmann::json {
                         const double value = access(member, config);
                         return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json();
                       }});
    return *this;
  }

  // An optional number (std::optional of int, std::uint64_t or double): read within [min, max] when
  // present, written only when set.
  template <typename Member, typename T = typename member_type<Member>::value_type>
  ConfigSchema& optional(std::string name, Member member, std::type_identity_t<T> min, std::type_identity_t<T> max,
                         std::string comment) {
    static_assert(std::is_same_v<member_type<Member>, std::optional<T>>, "an optional field is a std::optional");
    FieldInfo info{std::move(name), numeric_type<T>(), FieldRange<T>{min, max}, {}, std::move(comment), {}};
    info.optional = true;
    fields_.push_back({std::move(info),
                       [member, min, max](ConfigReader& reader, const char* key, Config& config) {
                         if (!reader.has(key)) return;
                         T value{};
                         reader.read(key, value, min, max);
                         access(member, config) = value;
                       },
                       [member](const Config& config) -> nlohmann::json {
                         const std::optional<T>& value = access(member, config);
                         return value ? nlohmann::json(*value) : nlohmann::json();
                       }});
    return *this;
  }

  // A list of strings (std::vector<std::string>), replaced as a whole when present.
  template <typename Member>
  ConfigSchema& list(std::string name, Member member, std::string comment) {
    static_assert(std::is_same_v<member_type<Member>, std::vector<std::string>>, "a list without a schema holds strings");
    add(FieldInfo{std::move(name), FieldType::text_list, {}, {}, std::move(comment), {}},
        [member](ConfigReader& reader, const char* key, Config& config) { reader.read(key, access(member, config)); },
        member);
    return *this;
  }

  // A list of objects (std::vector<T>), each element read over a default T by `schema` (which must
  // outlive this one, e.g. a static); replaced as a whole when present.
  template <typename Member, typename T = typename member_type<Member>::value_type>
  ConfigSchema& list(std::string name, Member member, const ConfigSchema<T>& schema, std::string comment) {
    static_assert(std::is_same_v<member_type<Member>, std::vector<T>>, "a list of objects is a std::vector");
    FieldInfo info{std::move(name), FieldType::object_list, {}, {}, std::move(comment), schema.fields()};
    info.element_defaults = schema.to_json(T{});
    fields_.push_back({std::move(info),
                       [member, &schema](ConfigReader& reader, const char* key, Config& config) {
                         std::vector<T> elements;
                         const bool present = reader.read_list(key, [&](ConfigReader& element) {
                           schema.read(element, elements.emplace_back());
                         });
                         if (present) access(member, config) = std::move(elements);
                       },
                       [member, &schema](const Config& config) {
                         nlohmann::json elements = nlohmann::json::array();
                         for (const T& element : access(member, config)) elements.push_back(schema.to_json(element));
                         return elements;
                       }});
    return *this;
  }

  // A rule over several fields, checked after reading (e.g. candidates >= branching): `check` throws
  // ConfigError, naming fields through the path function it is given.
  ConfigSchema& rule(std::function<void(const Config&, const std::function<std::string(const char*)>& path)> check) {
    rules_.push_back(std::move(check));
    return *this;
  }

  // A nested JSON object described by its own schema, which must outlive this one (e.g. a static).
  template <typename Member, typename T = member_type<Member>>
  ConfigSchema& object(std::string name, Member member, const ConfigSchema<T>& schema, std::string comment) {
    fields_.push_back({FieldInfo{std::move(name), FieldType::object, {}, {}, std::move(comment), schema.fields()},
                       [member, &schema](ConfigReader& reader, const char* key, Config& config) {
                         reader.read_object(key, [&](ConfigReader& nested) { schema.read(nested, access(member, config)); });
                       },
                       [member, &schema](const Config& config) { return schema.to_json(access(member, config)); }});
    return *this;
  }

  // Reads every described field that is present; absent ones keep their values. Unknown fields are the
  // caller's to reject (reader.reject_unknown_fields()), so that a struct can read more fields itself.
  void read(ConfigReader& reader, Config& config) const {
    for (const auto& entry : fields_) entry.read(reader, entry.info.name.c_str(), config);
    for (const auto& check : rules_) check(config, [&](const char* field) { return reader.field_path(field); });
  }
  // A default config with the fields of `json` read and unknown fields rejected.
  Config from_json(const nlohmann::json& json, const std::string& path) const {
    Config config;
    ConfigReader reader(json, path);
    read(reader, config);
    reader.reject_unknown_fields();
    return config;
  }
  nlohmann::json to_json(const Config& config) const {
    nlohmann::json json = nlohmann::json::object();
    for (const auto& entry : fields_) {
      nlohmann::json value = entry.write(config);
      if (!value.is_null()) json[entry.info.name] = std::move(value);
    }
    return json;
  }
  // Throws ConfigError, as reading would, when a value set in code is outside its field's range: a valid
  // config is one whose JSON reads back.
  void check_ranges(const Config& config, const std::string& path) const {
    const nlohmann::json json = to_json(config);
    Config copy = config;
    ConfigReader reader(json, path);
    read(reader, copy);
  }

  std::vector<FieldInfo> fields() const {
    std::vector<FieldInfo> infos;
    for (const auto& entry : fields_) infos.push_back(entry.info);
    return infos;
  }
  FieldInfo info(std::string_view dotted_name) const { return find_field(fields(), dotted_name); }
  // The range of a numeric field, for command-line options; throws std::logic_error when the field has no
  // range of type T (a programming error).
  template <typename T>
  FieldRange<T> range(std::string_view dotted_name) const {
    const FieldInfo field = info(dotted_name);
    if (const auto* range = std::get_if<FieldRange<T>>(&field.range)) return *range;
    throw std::logic_error("config field " + std::string(dotted_name) + " has no range of the requested type");
  }
  nlohmann::json describe() const { return describe_fields(fields(), to_json(Config{})); }

 private:
  struct Entry {
    FieldInfo info;
    std::function<void(ConfigReader&, const char*, Config&)> read;
    std::function<nlohmann::json(const Config&)> write;
  };

  template <typename Member, typename C>
  static decltype(auto) access(const Member& member, C& config) {
    return std::invoke(member, config);
  }

  template <typename Read, typename Member>
  void add(FieldInfo info, Read read, Member member) {
    fields_.push_back({std::move(info), std::move(read),
                       [member](const Config& config) -> nlohmann::json { return access(member, config); }});
  }

  template <typename T>
  static constexpr FieldType numeric_type() {
    if constexpr (std::is_same_v<T, int>) return FieldType::integer;
    if constexpr (std::is_same_v<T, std::uint64_t>) return FieldType::unsigned_integer;
    return FieldType::number;
  }

  std::vector<Entry> fields_;
  std::vector<std::function<void(const Config&, const std::function<std::string(const char*)>&)>> rules_;
};

}  // namespace pickahead

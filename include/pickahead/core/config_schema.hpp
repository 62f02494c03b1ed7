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

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/config.hpp"

namespace pickahead {

// Inclusive bounds; NaN is outside.
template <typename T>
struct FieldRange {
  T min{};
  T max{};
  bool contains(T value) const { return value >= min && value <= max; }
};

enum class FieldType { integer, unsigned_integer, number, boolean, text, choice, object };
std::string_view to_string(FieldType type);

// What a field is, independent of the struct that holds it.
struct FieldInfo {
  std::string name;
  FieldType type = FieldType::number;
  std::variant<std::monostate, FieldRange<int>, FieldRange<std::uint64_t>, FieldRange<double>> range;
  std::vector<std::string> choices;  // FieldType::choice: the accepted names
  std::string comment;
  std::vector<FieldInfo> nested;     // FieldType::object: its fields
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
  template <typename T>
  using Choices = std::vector<std::pair<T, std::string>>;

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

  // An enum written as one of `choices`' names.
  template <typename Member, typename T = member_type<Member>>
  ConfigSchema& choice(std::string name, Member member, Choices<T> choices, std::string comment) {
    FieldInfo info{std::move(name), FieldType::choice, {}, {}, std::move(comment), {}};
    for (const auto& entry : choices) info.choices.push_back(entry.second);
    const auto names = std::make_shared<const Choices<T>>(std::move(choices));
    fields_.push_back({std::move(info),
                       [member, names](ConfigReader& reader, const char* key, Config& config) {
                         T& value = access(member, config);
                         std::string text = name_of(*names, value);
                         reader.read(key, text);
                         value = value_of(*names, text, reader.field_path(key));
                       },
                       [member, names](const Config& config) -> nlohmann::json {
                         return name_of(*names, access(member, config));
                       }});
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
    for (const auto& entry : fields_) json[entry.info.name] = entry.write(config);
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

  template <typename T>
  static std::string name_of(const Choices<T>& choices, const T& value) {
    for (const auto& [v, name] : choices) {
      if (v == value) return name;
    }
    throw std::logic_error("a config choice without a name");
  }

  template <typename T>
  static T value_of(const Choices<T>& choices, const std::string& name, const std::string& path) {
    std::string names;
    for (const auto& [v, n] : choices) {
      if (n == name) return v;
      names += (names.empty() ? "" : ", ") + n;
    }
    throw ConfigError(path + " = \"" + name + "\" is not one of " + names);
  }

  std::vector<Entry> fields_;
};

}  // namespace pickahead

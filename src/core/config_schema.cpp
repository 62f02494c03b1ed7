#include "pickahead/core/config_schema.hpp"

#include <stdexcept>

namespace pickahead {

std::string_view to_string(FieldType type) {
  switch (type) {
    case FieldType::integer: return "integer";
    case FieldType::unsigned_integer: return "unsigned integer";
    case FieldType::number: return "number";
    case FieldType::boolean: return "boolean";
    case FieldType::text: return "string";
    case FieldType::choice: return "choice";
    case FieldType::object: return "object";
    case FieldType::text_list: return "list of strings";
    case FieldType::object_list: return "list of objects";
  }
  return "unknown";
}

const FieldInfo& find_field(const std::vector<FieldInfo>& fields, std::string_view dotted_name) {
  const auto dot = dotted_name.find('.');
  const std::string_view first = dotted_name.substr(0, dot);
  for (const FieldInfo& field : fields) {
    if (field.name != first) continue;
    if (dot == std::string_view::npos) return field;
    try {
      return find_field(field.nested, dotted_name.substr(dot + 1));
    } catch (const std::out_of_range&) {
      break;  // report the whole path below
    }
  }
  throw std::out_of_range("no config field " + std::string(dotted_name));
}

namespace {

void describe_into(nlohmann::json& out, const std::vector<FieldInfo>& fields, const nlohmann::json& defaults,
                   const std::string& prefix) {
  for (const FieldInfo& field : fields) {
    const std::string name = prefix + field.name;
    const nlohmann::json default_value = defaults.is_object() && defaults.contains(field.name) ? defaults.at(field.name)
                                                                                               : nlohmann::json();
    if (field.type == FieldType::object) {
      describe_into(out, field.nested, default_value, name + ".");
      continue;
    }
    nlohmann::json entry{{"name", name}, {"type", std::string(to_string(field.type))}, {"default", default_value},
                         {"comment", field.comment}};
    std::visit(
        [&](const auto& range) {
          if constexpr (!std::is_same_v<std::decay_t<decltype(range)>, std::monostate>) {
            entry["min"] = range.min;
            entry["max"] = range.max;
          }
        },
        field.range);
    if (!field.choices.empty()) entry["choices"] = field.choices;
    if (field.optional) entry["optional"] = true;
    out.push_back(std::move(entry));
    // An element's fields follow their list, named "list[].field".
    if (field.type == FieldType::object_list) describe_into(out, field.nested, field.element_defaults, name + "[].");
  }
}

}  // namespace

nlohmann::json describe_fields(const std::vector<FieldInfo>& fields, const nlohmann::json& defaults) {
  nlohmann::json out = nlohmann::json::array();
  describe_into(out, fields, defaults, "");
  return out;
}

}  // namespace pickahead

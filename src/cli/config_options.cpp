#include "config_options.hpp"

#include <cstdint>
#include <stdexcept>
#include <type_traits>
#include <variant>

namespace pickahead::cli {

namespace {

nlohmann::json::json_pointer pointer_of(std::string_view dotted) {
  std::string pointer = "/" + std::string(dotted);
  for (char& c : pointer) c = c == '.' ? '/' : c;
  return nlohmann::json::json_pointer(pointer);
}

}  // namespace

CLI::Validator field_range(const std::vector<FieldInfo>& fields, std::string_view name) {
  const FieldInfo& field = find_field(fields, name);
  return std::visit(
      [&](const auto& range) -> CLI::Validator {
        using Range = std::decay_t<decltype(range)>;
        if constexpr (std::is_same_v<Range, std::monostate>) {
          throw std::out_of_range("config field " + std::string(name) + " has no range");
        } else {
          return CLI::Range(range.min, range.max);
        }
      },
      field.range);
}

bool ConfigOptions::was_given(std::string_view field) const { return given_->contains(pointer_of(field)); }

CLI::Option* ConfigOptions::add(CLI::App& app, std::string_view field, const std::string& option, std::string help) {
  const FieldInfo& info = find_field(fields_, field);
  if (help.empty()) help = info.comment;
  const auto given = given_;
  const nlohmann::json::json_pointer pointer = pointer_of(field);
  const auto store = [given, pointer](auto value) { (*given)[pointer] = value; };
  CLI::Option* added = nullptr;
  switch (info.type) {
    case FieldType::integer:
      added = app.add_option_function<int>(option, store, help)->check(field_range(fields_, field));
      break;
    case FieldType::unsigned_integer:
      added = app.add_option_function<std::uint64_t>(option, store, help)->check(field_range(fields_, field));
      break;
    case FieldType::number:
      added = app.add_option_function<double>(option, store, help)->check(field_range(fields_, field));
      break;
    case FieldType::boolean:
      added = app.add_option_function<bool>(option, store, help);
      break;
    case FieldType::text:
      added = app.add_option_function<std::string>(option, store, help);
      break;
    case FieldType::choice:
      added = app.add_option_function<std::string>(option, store, help)->check(CLI::IsMember(info.choices));
      break;
    case FieldType::text_list:
      added = app.add_option_function<std::vector<std::string>>(option, store, help);
      break;
    case FieldType::object:
    case FieldType::object_list:
      throw std::logic_error("config field " + std::string(field) + " holds objects, not an option's value");
  }
  // Nothing to show for an empty default (a path not given, a list without elements).
  if (defaults_.contains(pointer) && !defaults_.at(pointer).empty() && defaults_.at(pointer) != "") {
    const nlohmann::json& value = defaults_.at(pointer);
    added->default_str(value.is_string() ? value.get<std::string>() : value.dump());
  }
  return added;
}

CLI::Option* ConfigOptions::add_flag(CLI::App& app, std::string_view field, const std::string& flag, bool value,
                                     const std::string& help) {
  if (find_field(fields_, field).type != FieldType::boolean) {
    throw std::logic_error("config field " + std::string(field) + " is not a boolean, not a flag");
  }
  const auto given = given_;
  const nlohmann::json::json_pointer pointer = pointer_of(field);
  return app.add_flag_function(flag, [given, pointer, value](std::int64_t) { (*given)[pointer] = value; }, help);
}

}  // namespace pickahead::cli

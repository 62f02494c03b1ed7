#pragma once
// The names of an enum's values, written once: to_string, parsing (with accepted aliases), the list of
// names for command-line checks and the config schema's choices all come from one table.
//
//   const NamedValues<PlanObjective>& plan_objective_names() {
//     static const NamedValues<PlanObjective> names("plan objective", {{PlanObjective::pph, "pph"}, ...});
//     return names;
//   }

#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pickahead {

template <typename Enum>
class NamedValues {
 public:
  // `what` names the kind of value in errors ("plan objective"); `aliases` are further accepted names.
  NamedValues(std::string what, std::initializer_list<std::pair<Enum, std::string>> names,
              std::initializer_list<std::pair<std::string, Enum>> aliases = {})
      : what_(std::move(what)), names_(names), aliases_(aliases) {}

  // The canonical name; throws std::logic_error for a value without one (a programming error).
  const std::string& name(Enum value) const {
    for (const auto& [v, n] : names_) {
      if (v == value) return n;
    }
    throw std::logic_error("a " + what_ + " without a name");
  }
  // The value of a canonical name or an alias; throws std::invalid_argument naming the value and the
  // canonical names.
  Enum parse(std::string_view name) const {
    for (const auto& [v, n] : names_) {
      if (n == name) return v;
    }
    for (const auto& [n, v] : aliases_) {
      if (n == name) return v;
    }
    throw std::invalid_argument("unknown " + what_ + " \"" + std::string(name) + "\" (expected " + listed() + ")");
  }
  bool contains(std::string_view name) const {
    for (const auto& [v, n] : names_) {
      if (n == name) return true;
    }
    for (const auto& [n, v] : aliases_) {
      if (n == name) return true;
    }
    return false;
  }
  // The canonical names in declaration order.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& entry : names_) out.push_back(entry.second);
    return out;
  }
  // Canonical names and aliases, e.g. for a command-line check.
  std::vector<std::string> accepted_names() const {
    std::vector<std::string> out = names();
    for (const auto& entry : aliases_) out.push_back(entry.first);
    return out;
  }
  // "a, b or c".
  std::string listed() const {
    std::string out;
    for (std::size_t k = 0; k < names_.size(); ++k) {
      if (k > 0) out += k + 1 == names_.size() ? " or " : ", ";
      out += names_[k].second;
    }
    return out;
  }
  const std::string& what() const { return what_; }

 private:
  std::string what_;
  std::vector<std::pair<Enum, std::string>> names_;
  std::vector<std::pair<std::string, Enum>> aliases_;
};

}  // namespace pickahead

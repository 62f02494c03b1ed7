// Where a dataset is: a SQLite file or a PostgreSQL URL, and the URL without its password.
#include <algorithm>
#include <stdexcept>
#include <string_view>

#include "pickahead/data/dataset.hpp"

namespace pickahead {

namespace {

bool starts_with(const std::string& text, std::string_view prefix) { return text.rfind(prefix, 0) == 0; }

}  // namespace

DatasetLocation DatasetLocation::parse(const std::string& value) {
  if (value.empty()) throw std::invalid_argument("dataset location is empty (give a file path or postgresql://...)");
  DatasetLocation location;
  if (starts_with(value, "postgresql://") || starts_with(value, "postgres://")) {
    location.engine = DatasetEngine::postgresql;
    location.target = value;
  } else {
    location.target = starts_with(value, "sqlite:") ? value.substr(7) : value;
    if (location.target.empty()) throw std::invalid_argument("dataset location '" + value + "' names no file");
  }
  location.display = redact_dataset_location(value);
  return location;
}

std::string redact_dataset_location(const std::string& value) {
  if (!starts_with(value, "postgresql://") && !starts_with(value, "postgres://")) return value;
  std::string result = value;
  // user:password@ in the authority (before the first '/' after the scheme).
  const std::size_t authority = result.find("://") + 3;
  const std::size_t authority_end = std::min(result.find('/', authority), result.find('?', authority));
  const std::size_t at = result.rfind('@', authority_end);
  if (at != std::string::npos && at >= authority) {
    const std::size_t colon = result.find(':', authority);
    if (colon != std::string::npos && colon < at) result.erase(colon, at - colon);
  }
  // password=... among the query parameters.
  const std::size_t query = result.find('?');
  if (query != std::string::npos) {
    std::string kept;
    std::size_t begin = query + 1;
    while (begin <= result.size()) {
      const std::size_t end = std::min(result.find('&', begin), result.size());
      const std::string parameter = result.substr(begin, end - begin);
      if (!parameter.empty() && !starts_with(parameter, "password=")) kept += (kept.empty() ? "" : "&") + parameter;
      begin = end + 1;
    }
    result = result.substr(0, query) + (kept.empty() ? "" : "?" + kept);
  }
  return result;
}

}  // namespace pickahead

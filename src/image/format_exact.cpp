#include "pickahead/image/format_exact.hpp"

#include <charconv>

namespace pickahead {

std::string format_exact(double value) {
  char buffer[64];  // to_chars needs at most 24 characters for a double
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

}  // namespace pickahead

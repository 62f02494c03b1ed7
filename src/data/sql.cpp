#include "sql.hpp"

#include <stdexcept>

namespace pickahead::sql {

namespace {

const char* type_name(const Value& value) {
  constexpr const char* names[] = {"NULL", "an integer", "a real number", "text", "bytes"};
  return names[value.index()];
}

[[noreturn]] void wrong_type(const Value& value, const char* wanted, std::size_t row, std::size_t column) {
  throw std::runtime_error("dataset: row " + std::to_string(row) + " column " + std::to_string(column) + " holds " +
                           type_name(value) + ", not " + wanted);
}

}  // namespace

const Value& Rows::at(std::size_t row, std::size_t column) const {
  if (row >= rows_.size() || column >= rows_[row].size()) {
    throw std::out_of_range("dataset: no row " + std::to_string(row) + " column " + std::to_string(column));
  }
  return rows_[row][column];
}

std::int64_t Rows::int64(std::size_t row, std::size_t column) const {
  const Value& value = at(row, column);
  if (const auto* integer = std::get_if<std::int64_t>(&value)) return *integer;
  wrong_type(value, "an integer", row, column);
}

double Rows::real(std::size_t row, std::size_t column) const {
  const Value& value = at(row, column);
  if (const auto* real = std::get_if<double>(&value)) return *real;
  if (const auto* integer = std::get_if<std::int64_t>(&value)) return static_cast<double>(*integer);
  wrong_type(value, "a real number", row, column);
}

std::optional<double> Rows::optional_real(std::size_t row, std::size_t column) const {
  if (is_null(row, column)) return std::nullopt;
  return real(row, column);
}

const std::string& Rows::text(std::size_t row, std::size_t column) const {
  const Value& value = at(row, column);
  if (const auto* text = std::get_if<std::string>(&value)) return *text;
  wrong_type(value, "text", row, column);
}

const std::vector<std::uint8_t>& Rows::blob(std::size_t row, std::size_t column) const {
  const Value& value = at(row, column);
  if (const auto* bytes = std::get_if<std::vector<std::uint8_t>>(&value)) return *bytes;
  wrong_type(value, "bytes", row, column);
}

bool Rows::is_null(std::size_t row, std::size_t column) const {
  return std::holds_alternative<std::nullptr_t>(at(row, column));
}

void Connection::fail(const std::string& problem) const {
  throw std::runtime_error("dataset '" + location() + "': " + problem);
}

}  // namespace pickahead::sql

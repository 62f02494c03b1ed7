#pragma once
// Building blocks of the report's HTML (internal to the report module): embedded pictures, numbers with
// their standard error, tables (escaping: core/text.hpp).

#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/text.hpp"

namespace pickahead::report {

std::string base64(std::string_view bytes);
// A data URI of an .svg or .png file (its bytes as they are). Throws std::runtime_error naming the file
// when it cannot be read.
std::string data_uri_of_file(const std::filesystem::path& file);
std::string data_uri_of_svg(const std::string& svg);

// The number at `key` of `object`, when there is one.
std::optional<double> number_at(const nlohmann::json& object, const std::string& key);
// "value ± error" (error from `key` + "_stderr" when present), both multiplied by `scale`, with `decimals`
// decimals; "–" when `key` is missing.
std::string with_error(const nlohmann::json& object, const std::string& key, double scale = 1.0, int decimals = 1);
std::string fixed(double value, int decimals);
// A JSON value for a table cell: numbers with up to 4 significant digits, strings as they are.
std::string cell_text(const nlohmann::json& value);

// The page, section by section. Cells are HTML (escape text first).
class Page {
 public:
  void heading(int level, const std::string& text, const std::string& id = "");
  void paragraph_html(const std::string& html);
  void paragraph(const std::string& text) { paragraph_html(escape_xml(text)); }
  void table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
             const std::string& caption = "");
  // A figure from an image URI (data:), with its caption below.
  void figure(const std::string& uri, const std::string& caption, const std::string& alt);
  void raw(const std::string& html) { out_ << html; }
  std::string str() const { return out_.str(); }

 private:
  std::ostringstream out_;
};

}  // namespace pickahead::report

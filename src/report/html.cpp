#include "html.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace pickahead::report {

std::string base64(std::string_view bytes) {
  static constexpr char alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16 | static_cast<unsigned char>(bytes[i + 1]) << 8 |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += {alphabet[v >> 18], alphabet[(v >> 12) & 63], alphabet[(v >> 6) & 63], alphabet[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += {alphabet[v >> 18], alphabet[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16 | static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += {alphabet[v >> 18], alphabet[(v >> 12) & 63], alphabet[(v >> 6) & 63], '='};
  }
  return out;
}

std::string data_uri_of_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("report: cannot read " + file.string());
  const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::string type = file.extension() == ".svg" ? "image/svg+xml" : "image/png";
  return "data:" + type + ";base64," + base64(bytes);
}

std::string data_uri_of_svg(const std::string& svg) { return "data:image/svg+xml;base64," + base64(svg); }

std::optional<double> number_at(const nlohmann::json& object, const std::string& key) {
  if (!object.is_object()) return std::nullopt;
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number()) return std::nullopt;
  return it->get<double>();
}

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

std::string with_error(const nlohmann::json& object, const std::string& key, double scale, int decimals) {
  const auto value = number_at(object, key);
  if (!value) return "–";
  std::string text = fixed(*value * scale, decimals);
  if (const auto error = number_at(object, key + "_stderr")) text += " ± " + fixed(*error * scale, decimals);
  return text;
}

std::string cell_text(const nlohmann::json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_boolean()) return value.get<bool>() ? "yes" : "no";
  if (value.is_number_integer()) return std::to_string(value.get<long long>());
  if (value.is_number()) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.4g", value.get<double>());
    return buffer;
  }
  if (value.is_null()) return "–";
  return value.dump();
}

void Page::heading(int level, const std::string& text, const std::string& id) {
  out_ << "<h" << level << (id.empty() ? "" : " id=\"" + escape_xml(id) + "\"") << ">" << escape_xml(text) << "</h" << level
       << ">\n";
}

void Page::paragraph_html(const std::string& html) { out_ << "<p>" << html << "</p>\n"; }

void Page::table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                 const std::string& caption) {
  out_ << "<table>\n";
  if (!caption.empty()) out_ << "<caption>" << escape_xml(caption) << "</caption>\n";
  out_ << "<tr>";
  for (const std::string& h : header) out_ << "<th>" << escape_xml(h) << "</th>";
  out_ << "</tr>\n";
  for (const auto& row : rows) {
    out_ << "<tr>";
    for (const std::string& cell : row) out_ << "<td>" << cell << "</td>";
    out_ << "</tr>\n";
  }
  out_ << "</table>\n";
}

void Page::figure(const std::string& uri, const std::string& caption, const std::string& alt) {
  out_ << "<figure><img src=\"" << uri << "\" alt=\"" << escape_xml(alt) << "\"><figcaption>" << escape_xml(caption)
       << "</figcaption></figure>\n";
}

}  // namespace pickahead::report

#pragma once
// Text helpers shared by the writers of HTML and SVG.

#include <string>
#include <string_view>

namespace pickahead {

// `text` with &, <, > and " as XML entities: safe as XML or HTML text and as an attribute value in
// double quotes.
std::string escape_xml(std::string_view text);

}  // namespace pickahead

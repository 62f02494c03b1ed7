#include <gtest/gtest.h>

#include "pickahead/core/text.hpp"

namespace pickahead {
namespace {

TEST(EscapeXml, ReplacesTheFourSpecialCharacters) {
  EXPECT_EQ(escape_xml("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
  EXPECT_EQ(escape_xml("&amp;"), "&amp;amp;");  // escaped once more: the text is taken literally
  EXPECT_EQ(escape_xml("sigma_a^2 (+- s.e.) 'x' \xc2\xb1"), "sigma_a^2 (+- s.e.) 'x' \xc2\xb1");  // the rest as it is
  EXPECT_EQ(escape_xml(""), "");
}

}  // namespace
}  // namespace pickahead

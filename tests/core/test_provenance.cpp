#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "pickahead/core/provenance.hpp"

namespace pickahead {
namespace {

TEST(Provenance, NamesTheCommitTheMachineAndTheTime) {
  const nlohmann::json p = provenance();
  const std::string commit = p.at("commit").get<std::string>();
  // This test runs from a build of a clone: git knows the commit (a hash, maybe "-dirty").
  EXPECT_TRUE(std::regex_match(commit, std::regex("[0-9a-f]{7,40}(-dirty)?|.*-g[0-9a-f]{7,40}(-dirty)?"))) << commit;
  EXPECT_GE(p.at("machine").at("cores").get<int>(), 1);
  EXPECT_FALSE(p.at("machine").at("cpu").get<std::string>().empty());
  EXPECT_TRUE(std::regex_match(p.at("time_utc").get<std::string>(), std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")));
}

}  // namespace
}  // namespace pickahead

// Table I's rows are data: named once, each compared with an earlier row, the paper's figures on its rows.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "pickahead/experiments/table_one.hpp"

namespace pickahead {
namespace {

TEST(TableOne, RowsAreNamedOnceComparedWithAnEarlierRowAndReplacePlaceholders) {
  std::set<std::string> names;
  bool ablations = false;
  for (const TableOneRow& row : table_one_rows()) {
    EXPECT_TRUE(names.insert(row.name).second) << row.name;
    if (*row.against) {
      EXPECT_TRUE(names.count(row.against)) << row.name << " is compared with a later row";
    }
    EXPECT_EQ(row.paper.has_value(), !row.ablation) << row.name << ": the paper's rows carry its figures";
    ablations = ablations || row.ablation;
    EXPECT_FALSE(ablations && !row.ablation) << row.name << ": main rows before the ablations";
  }
  const TableOneModels models{"m.pt", "mm.pt", "t.pt", "p.pt", "v.pt"};
  const auto words = table_one_run_words(table_one_rows().at(3), models);  // single-prediction
  EXPECT_EQ(words, (std::vector<std::string>{"--policy", "single", "--model", "m.pt", "--transition", "t.pt"}));
}

}  // namespace
}  // namespace pickahead

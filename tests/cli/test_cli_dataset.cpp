// `pickahead dataset`.
#include "cli_test_util.hpp"

namespace pickahead::test {
namespace {

// A PostgreSQL dataset that cannot be reached: exit 1, the URI named without its password.
TEST(CliDataset, UnreachableDatasetServerIsAnErrorWithoutThePassword) {
  const Result r = run("dataset info postgresql://robot:s3cret@127.0.0.1:1/bins?connect_timeout=2");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("postgresql://robot@127.0.0.1:1/bins"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("s3cret"), std::string::npos) << r.output;
  // A SQLite path that does not exist is still refused by the argument check.
  EXPECT_EQ(run("dataset info /no/such/dataset.db").exit_code, 2);
}

}  // namespace
}  // namespace pickahead::test

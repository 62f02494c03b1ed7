#pragma once
// The throwaway PostgreSQL server of the tests: CTest's fixture `postgres` (tests/CMakeLists.txt) starts
// it with scripts/throwaway-postgres before the tests that need it and stops it after them, and hands
// its state directory over in PICKAHEAD_TEST_POSTGRES_STATE. Each test makes a database of its own.
// Link PostgreSQL::PostgreSQL (libpq).

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>

namespace pickahead::test {

// The maintenance database's URI, or nullopt when the tests run outside CTest's fixture.
inline std::optional<std::string> test_postgres_uri() {
  const char* state = std::getenv("PICKAHEAD_TEST_POSTGRES_STATE");
  if (state == nullptr) return std::nullopt;
  std::ifstream in(std::string(state) + "/uri");
  std::string uri;
  if (!(in >> uri)) throw std::runtime_error(std::string("no server URI in ") + state + "/uri (did the fixture start?)");
  return uri;
}

// Runs SQL on `uri` through libpq, throwing with the server's message.
inline void postgres_exec(const std::string& uri, const std::string& sql) {
  PGconn* connection = PQconnectdb(uri.c_str());
  if (PQstatus(connection) != CONNECTION_OK) {
    const std::string message = PQerrorMessage(connection);
    PQfinish(connection);
    throw std::runtime_error("cannot connect to " + uri + ": " + message);
  }
  PGresult* result = PQexec(connection, sql.c_str());
  const bool ok = PQresultStatus(result) == PGRES_COMMAND_OK || PQresultStatus(result) == PGRES_TUPLES_OK;
  const std::string message = PQresultErrorMessage(result);
  PQclear(result);
  PQfinish(connection);
  if (!ok) throw std::runtime_error("'" + sql + "' on " + uri + ": " + message);
}

// `uri` with its database replaced by `database`.
inline std::string with_database(const std::string& uri, const std::string& database) {
  const std::size_t slash = uri.find('/', uri.find("://") + 3);
  const std::size_t query = uri.find('?');
  return uri.substr(0, slash) + "/" + database + (query == std::string::npos ? "" : uri.substr(query));
}

// A new, empty database named after the running test; returns its URI. Skips the test when there is no
// server (outside CTest).
#define PICKAHEAD_TEST_DATABASE_OR_SKIP(variable)                                                      \
  const auto variable##_server = ::pickahead::test::test_postgres_uri();                               \
  if (!variable##_server) GTEST_SKIP() << "no PostgreSQL test server: run through ctest (fixture postgres)"; \
  const std::string variable = ::pickahead::test::create_test_database(*variable##_server)

inline std::string create_test_database(const std::string& server_uri) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = "t_" + std::string(info->name()).substr(0, 40) + "_" + std::to_string(std::random_device{}() % 1000000);
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) {
    return std::isalnum(c) ? static_cast<char>(std::tolower(c)) : '_';
  });
  postgres_exec(server_uri, "CREATE DATABASE " + name);
  return with_database(server_uri, name);
}

}  // namespace pickahead::test

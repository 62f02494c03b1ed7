#include "sqlite.hpp"

#include <limits>
#include <stdexcept>

namespace pickahead::sqlite {

Connection::Connection(const std::string& path, int flags) : path_(path) {
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    // sqlite3_open_v2 allocates a handle even on failure, to carry the message.
    const std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    fail_plain("cannot open (" + message + ")");
  }
  sqlite3_extended_result_codes(db_, 1);
}

Connection::~Connection() {
  // sqlite3_close_v2 defers the close until statements still alive are finalized, instead of failing.
  sqlite3_close_v2(db_);
}

void Connection::fail(const std::string& what) const {
  fail_plain(what + ": " + sqlite3_errmsg(db_));
}

void Connection::fail_plain(const std::string& problem) const {
  throw std::runtime_error("dataset '" + path_ + "': " + problem);
}

void Connection::exec(const char* sql, const std::string& what) {
  char* message = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &message);
  if (rc != SQLITE_OK) {
    const std::string text = message != nullptr ? message : sqlite3_errstr(rc);
    sqlite3_free(message);
    fail_plain(what + ": " + text);
  }
}

Statement::Statement(const Connection& connection, std::string_view sql, bool persistent) : connection_(connection) {
  if (sql.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    connection.fail_plain("SQL statement too long");
  }
  const unsigned flags = persistent ? SQLITE_PREPARE_PERSISTENT : 0u;
  if (sqlite3_prepare_v3(connection.get(), sql.data(), static_cast<int>(sql.size()), flags, &statement_, nullptr) !=
      SQLITE_OK) {
    connection.fail("cannot prepare '" + std::string(sql.substr(0, 60)) + "'");
  }
}

Statement::~Statement() { sqlite3_finalize(statement_); }

void Statement::check_bind(int rc, int index) {
  if (rc != SQLITE_OK) connection_.fail("cannot bind parameter " + std::to_string(index));
}

Statement& Statement::bind(int index, std::int64_t value) {
  check_bind(sqlite3_bind_int64(statement_, index, value), index);
  return *this;
}

Statement& Statement::bind(int index, double value) {
  check_bind(sqlite3_bind_double(statement_, index, value), index);
  return *this;
}

Statement& Statement::bind(int index, const std::optional<double>& value) {
  check_bind(value ? sqlite3_bind_double(statement_, index, *value) : sqlite3_bind_null(statement_, index), index);
  return *this;
}

Statement& Statement::bind(int index, std::string_view text) {
  // SQLITE_TRANSIENT: SQLite copies the text, so temporaries may be bound.
  check_bind(sqlite3_bind_text64(statement_, index, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8), index);
  return *this;
}

Statement& Statement::bind_blob(int index, const void* data, std::size_t size) {
  check_bind(sqlite3_bind_blob64(statement_, index, data, size, SQLITE_STATIC), index);
  return *this;
}

bool Statement::step(const std::string& what) {
  const int rc = sqlite3_step(statement_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  connection_.fail(what);
}

void Statement::run(const std::string& what) {
  if (step(what)) connection_.fail_plain(what + ": statement returned a row");
}

void Statement::reset() {
  // The return value repeats the last step's error, which has been reported already.
  sqlite3_reset(statement_);
  sqlite3_clear_bindings(statement_);
}

std::optional<double> Statement::optional_real(int column) const {
  if (is_null(column)) return std::nullopt;
  return real(column);
}

std::string Statement::text(int column) const {
  const unsigned char* text = sqlite3_column_text(statement_, column);
  const int bytes = sqlite3_column_bytes(statement_, column);
  if (text == nullptr) return {};
  return std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(bytes));
}

std::span<const std::uint8_t> Statement::blob(int column) const {
  // sqlite3_column_bytes after sqlite3_column_blob, as SQLite documents, so no conversion intervenes.
  const auto* data = static_cast<const std::uint8_t*>(sqlite3_column_blob(statement_, column));
  const int bytes = sqlite3_column_bytes(statement_, column);
  if (data == nullptr) return {};
  return {data, static_cast<std::size_t>(bytes)};
}

Transaction::Transaction(Connection& connection, Kind kind) : connection_(connection) {
  connection_.exec(kind == Kind::write ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED", "cannot begin a transaction");
  open_ = true;
}

Transaction::~Transaction() {
  // A failed COMMIT may already have rolled back; only roll back what is still open. Errors here are
  // ignored: the destructor runs while another exception is on its way out.
  if (open_ && sqlite3_get_autocommit(connection_.get()) == 0) {
    sqlite3_exec(connection_.get(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

void Transaction::commit() {
  connection_.exec("COMMIT", "cannot commit");
  open_ = false;
}

}  // namespace pickahead::sqlite

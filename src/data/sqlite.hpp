#pragma once
// A thin RAII layer over the SQLite C API for the dataset: connections, prepared statements and
// transactions that throw std::runtime_error naming the database path, what was being done and SQLite's
// message. Internal to src/data.

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace pickahead::sqlite {

class Connection {
 public:
  // flags: SQLITE_OPEN_* for sqlite3_open_v2.
  Connection(const std::string& path, int flags);
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection();

  sqlite3* get() const { return db_; }
  const std::string& path() const { return path_; }

  // Throws "dataset '<path>': <what>" followed by SQLite's current error message.
  [[noreturn]] void fail(const std::string& what) const;
  // Throws "dataset '<path>': <problem>" (no SQLite message).
  [[noreturn]] void fail_plain(const std::string& problem) const;
  // Runs SQL without results (may be several statements); `what` names the step for errors.
  void exec(const char* sql, const std::string& what);

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

class Statement {
 public:
  // persistent: the statement is cached and reused many times (a hint to SQLite's allocator).
  Statement(const Connection& connection, std::string_view sql, bool persistent = false);
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  // Parameters are 1-based, as in SQLite.
  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, double value);
  Statement& bind(int index, const std::optional<double>& value);
  Statement& bind(int index, std::string_view text);
  // The blob must stay alive until the statement is stepped (it is not copied).
  Statement& bind_blob(int index, const void* data, std::size_t size);

  // true: a row is available; false: done. `what` names the step for errors.
  bool step(const std::string& what);
  // Steps a statement that must produce no row (INSERT, UPDATE, ...).
  void run(const std::string& what);
  // Makes the statement ready for new bindings; cached statements are reset after every use so that
  // none keeps a read transaction open.
  void reset();

  std::int64_t int64(int column) const { return sqlite3_column_int64(statement_, column); }
  int integer(int column) const { return sqlite3_column_int(statement_, column); }
  double real(int column) const { return sqlite3_column_double(statement_, column); }
  std::optional<double> optional_real(int column) const;
  std::string text(int column) const;
  bool is_null(int column) const { return sqlite3_column_type(statement_, column) == SQLITE_NULL; }
  // Valid until the statement is stepped, reset or destroyed.
  std::span<const std::uint8_t> blob(int column) const;

 private:
  void check_bind(int rc, int index);
  const Connection& connection_;
  sqlite3_stmt* statement_ = nullptr;
};

// Resets a (cached) statement when leaving the scope, also when an exception leaves it.
class ResetGuard {
 public:
  explicit ResetGuard(Statement& statement) : statement_(statement) {}
  ResetGuard(const ResetGuard&) = delete;
  ResetGuard& operator=(const ResetGuard&) = delete;
  ~ResetGuard() { statement_.reset(); }

 private:
  Statement& statement_;
};

// BEGIN on construction; ROLLBACK on destruction unless commit() succeeded. Write transactions begin
// IMMEDIATE, taking the write lock up front: a deferred transaction that reads first and then writes
// can fail with SQLITE_BUSY half way when another process writes, which the busy timeout cannot fix.
class Transaction {
 public:
  enum class Kind { read, write };
  Transaction(Connection& connection, Kind kind);
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();
  void commit();

 private:
  Connection& connection_;
  bool open_ = false;
};

}  // namespace pickahead::sqlite

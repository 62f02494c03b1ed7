#pragma once
// The little the dataset needs from a SQL database, so that one implementation of Dataset (dataset.cpp)
// runs over SQLite (sqlite.hpp) and PostgreSQL (postgres.hpp). Internal to src/data.
//
// SQL is written once, in the subset both engines share, with numbered parameters ?1, ?2, ... (the
// PostgreSQL driver turns them into $1, $2, ...); only the schema's DDL differs per engine (Dialect).
// Query results are read into memory whole: the dataset's queries return at most one row per action.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "pickahead/data/dataset.hpp"

namespace pickahead::sql {

struct Blob {
  std::span<const std::uint8_t> bytes;
};

// A query parameter. The blob and text are not copied: they must outlive the call.
using Parameter = std::variant<std::nullptr_t, std::int64_t, double, std::string_view, Blob>;

inline Parameter optional_parameter(const std::optional<double>& value) {
  return value ? Parameter(*value) : Parameter(nullptr);
}

// A value of a result: NULL, an integer, a real number, text or bytes.
using Value = std::variant<std::nullptr_t, std::int64_t, double, std::string, std::vector<std::uint8_t>>;

class Rows {
 public:
  std::size_t size() const { return rows_.size(); }
  bool empty() const { return rows_.empty(); }
  void add_row(std::vector<Value> row) { rows_.push_back(std::move(row)); }

  // Typed access; throws std::runtime_error when the value has another type (an integer reads as a
  // real number too, as both engines return integers for integer columns).
  std::int64_t int64(std::size_t row, std::size_t column) const;
  int integer(std::size_t row, std::size_t column) const { return static_cast<int>(int64(row, column)); }
  double real(std::size_t row, std::size_t column) const;
  std::optional<double> optional_real(std::size_t row, std::size_t column) const;
  const std::string& text(std::size_t row, std::size_t column) const;
  const std::vector<std::uint8_t>& blob(std::size_t row, std::size_t column) const;
  bool is_null(std::size_t row, std::size_t column) const;

 private:
  const Value& at(std::size_t row, std::size_t column) const;
  std::vector<std::vector<Value>> rows_;
};

class Connection {
 public:
  virtual ~Connection() = default;

  virtual DatasetEngine engine() const = 0;
  // How errors and Dataset::path() name the database: the file path, or the URI without a password.
  virtual const std::string& location() const = 0;

  // Statements without parameters or results, possibly several; `what` names the step for errors.
  virtual void exec(std::string_view sql, const std::string& what) = 0;
  // One statement with numbered parameters ?1 ... ?N (parameters[k] is ?k+1). Statements run often are
  // prepared once and reused.
  virtual Rows query(std::string_view sql, std::span<const Parameter> parameters, const std::string& what) = 0;
  Rows query(std::string_view sql, std::initializer_list<Parameter> parameters, const std::string& what) {
    return query(sql, std::span<const Parameter>(parameters.begin(), parameters.size()), what);
  }
  // Tables of the dataset's schema (the current schema / the main database).
  virtual std::vector<std::string> table_names() = 0;

  // write: the transaction will write (SQLite takes the write lock up front, see sqlite.hpp).
  virtual void begin(bool write) = 0;
  virtual void commit() = 0;
  virtual void rollback() noexcept = 0;  // only what is still open; errors are ignored

  // Engine-specific steps of Dataset::open around the engine-neutral schema work in dataset.cpp.
  // Before creating the schema of a new database, outside any transaction (SQLite: WAL mode).
  virtual void prepare_new_database() {}
  // Inside the write transaction that creates or migrates the schema, before looking at the tables
  // again: keeps two processes opening a new database at once from both creating it.
  virtual void lock_for_schema_change() {}
  // Inside that transaction, after creating the schema (SQLite: the file header's application id).
  virtual void mark_new_database() {}
  // After the schema was checked (SQLite: WAL, synchronous and foreign key settings).
  virtual void finish_open(bool read_only) { (void)read_only; }
  // Problems the engine's own checks find, one per entry (SQLite: integrity_check, foreign_key_check).
  virtual std::vector<std::string> engine_integrity_problems() { return {}; }
  struct StorageBytes {
    std::uint64_t main = 0;  // the database file, or the dataset's tables and indexes on the server
    std::uint64_t log = 0;   // SQLite's write-ahead log; 0 for the server
  };
  virtual StorageBytes storage_bytes() = 0;

  // Throws std::runtime_error "dataset '<location>': <problem>".
  [[noreturn]] void fail(const std::string& problem) const;
};

// BEGIN on construction; ROLLBACK on destruction unless commit() succeeded.
class Transaction {
 public:
  Transaction(Connection& connection, bool write) : connection_(connection) {
    connection_.begin(write);
    open_ = true;
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction() {
    if (open_) connection_.rollback();
  }
  void commit() {
    connection_.commit();
    open_ = false;
  }

 private:
  Connection& connection_;
  bool open_ = false;
};

}  // namespace pickahead::sql

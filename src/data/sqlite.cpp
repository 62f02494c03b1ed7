#include "sqlite.hpp"

#include <sqlite3.h>

#include <filesystem>
#include <limits>
#include <map>
#include <stdexcept>

namespace pickahead::sqlite {

namespace {

namespace fs = std::filesystem;

// 'PiKa' in the file header (PRAGMA application_id), so that tools such as file(1) can tell a pickahead
// dataset from other SQLite files without reading tables.
constexpr std::int32_t application_id = 0x50694b61;

// Writers wait this long for another process's write lock before failing with "database is locked".
constexpr int busy_timeout_ms = 10000;

std::uint64_t file_size_or_zero(const std::string& path) {
  std::error_code error;
  const auto size = fs::file_size(path, error);
  return error ? 0 : static_cast<std::uint64_t>(size);
}

class SqliteConnection final : public sql::Connection {
 public:
  SqliteConnection(const std::string& path, bool read_only) : path_(path) {
    const int flags = read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
    if (rc != SQLITE_OK) {
      // sqlite3_open_v2 allocates a handle even on failure, to carry the message.
      const std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
      sqlite3_close(db_);
      db_ = nullptr;
      fail("cannot open (" + message + ")");
    }
    sqlite3_extended_result_codes(db_, 1);
    sqlite3_busy_timeout(db_, busy_timeout_ms);
  }

  ~SqliteConnection() override {
    for (auto& [sql, statement] : cache_) sqlite3_finalize(statement);
    // sqlite3_close_v2 defers the close until statements still alive are finalized, instead of failing.
    sqlite3_close_v2(db_);
  }

  using sql::Connection::query;
  DatasetEngine engine() const override { return DatasetEngine::sqlite; }
  const std::string& location() const override { return path_; }

  void exec(std::string_view sql, const std::string& what) override {
    char* message = nullptr;
    const int rc = sqlite3_exec(db_, std::string(sql).c_str(), nullptr, nullptr, &message);
    if (rc != SQLITE_OK) {
      const std::string text = message != nullptr ? message : sqlite3_errstr(rc);
      sqlite3_free(message);
      fail(what + ": " + text);
    }
  }

  sql::Rows query(std::string_view sql, std::span<const sql::Parameter> parameters, const std::string& what) override {
    sqlite3_stmt* statement = prepared(sql);
    // Reset after every use, also on errors, so that no cached statement keeps a read transaction open.
    struct Reset {
      sqlite3_stmt* s;
      ~Reset() {
        sqlite3_reset(s);
        sqlite3_clear_bindings(s);
      }
    } reset{statement};
    for (std::size_t k = 0; k < parameters.size(); ++k) bind(statement, static_cast<int>(k + 1), parameters[k]);
    sql::Rows rows;
    const int columns = sqlite3_column_count(statement);
    for (;;) {
      const int rc = sqlite3_step(statement);
      if (rc == SQLITE_DONE) break;
      if (rc != SQLITE_ROW) fail_with_message(what);
      std::vector<sql::Value> row;
      row.reserve(static_cast<std::size_t>(columns));
      for (int c = 0; c < columns; ++c) row.push_back(column_value(statement, c));
      rows.add_row(std::move(row));
    }
    return rows;
  }

  // The first read of the file: this is where SQLite notices that a file is not a database at all.
  std::vector<std::string> table_names() override {
    std::vector<std::string> names;
    sqlite3_stmt* statement = nullptr;
    int rc = sqlite3_prepare_v2(db_, "SELECT name FROM sqlite_master WHERE type = 'table'", -1, &statement, nullptr);
    while (rc == SQLITE_OK || rc == SQLITE_ROW) {
      rc = sqlite3_step(statement);
      if (rc == SQLITE_ROW) {
        const unsigned char* name = sqlite3_column_text(statement, 0);
        if (name != nullptr) names.emplace_back(reinterpret_cast<const char*>(name));
      }
    }
    const std::string message = sqlite3_errmsg(db_);
    sqlite3_finalize(statement);
    if (rc != SQLITE_DONE) {
      switch (rc & 0xff) {
        case SQLITE_NOTADB: fail("not a SQLite database (" + message + ")");
        case SQLITE_CORRUPT: fail("damaged SQLite database (" + message + ")");
        default: fail("cannot read (" + message + ")");
      }
    }
    return names;
  }

  void begin(bool write) override { exec(write ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED", "cannot begin a transaction"); }
  void commit() override { exec("COMMIT", "cannot commit"); }
  void rollback() noexcept override {
    // A failed COMMIT may already have rolled back; only roll back what is still open.
    if (sqlite3_get_autocommit(db_) == 0) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }

  // WAL cannot be switched on inside a transaction, so before the schema; it is stored in the file.
  void prepare_new_database() override { exec("PRAGMA journal_mode = WAL", "cannot switch to WAL mode"); }

  void mark_new_database() override {
    exec("PRAGMA application_id = " + std::to_string(application_id), "cannot set application_id");
  }

  void finish_open(bool read_only) override {
    if (!read_only) {
      // Already WAL when we created the file; this converts a copy that was switched back (e.g. by a tool).
      const sql::Rows journal = query("PRAGMA journal_mode = WAL", {}, "cannot switch to WAL mode");
      const std::string mode = journal.empty() ? "" : journal.text(0, 0);
      if (mode != "wal") fail("cannot switch to WAL mode (journal_mode is '" + mode + "')");
    }
    // NORMAL in WAL mode: a commit survives a killed process (the WAL is in the OS cache) and the file
    // is never corrupted; only a power loss may undo the last commits. FULL would fsync every action.
    exec("PRAGMA synchronous = NORMAL", "cannot set synchronous");
    exec("PRAGMA foreign_keys = ON", "cannot enable foreign keys");
  }

  std::vector<std::string> engine_integrity_problems() override {
    std::vector<std::string> problems;
    const sql::Rows check = query("PRAGMA integrity_check", {}, "cannot run integrity_check");
    for (std::size_t r = 0; r < check.size(); ++r) {
      if (check.text(r, 0) != "ok") problems.push_back(check.text(r, 0));
    }
    const sql::Rows foreign = query("PRAGMA foreign_key_check", {}, "cannot run foreign_key_check");
    for (std::size_t r = 0; r < foreign.size(); ++r) {
      problems.push_back("foreign key: " + foreign.text(r, 0) + " row " + std::to_string(foreign.int64(r, 1)) +
                         " refers to a missing row of " + foreign.text(r, 2));
    }
    return problems;
  }

  StorageBytes storage_bytes() override {
    // SQLite's own name of the file is absolute, so this does not depend on the working directory.
    const char* file = sqlite3_db_filename(db_, "main");
    const std::string main_file = file != nullptr && *file != '\0' ? file : path_;
    return {file_size_or_zero(main_file), file_size_or_zero(main_file + "-wal")};
  }

 private:
  [[noreturn]] void fail_with_message(const std::string& what) const { fail(what + ": " + sqlite3_errmsg(db_)); }

  sqlite3_stmt* prepared(std::string_view sql) {
    const std::string key(sql);
    if (auto found = cache_.find(key); found != cache_.end()) return found->second;
    if (sql.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) fail("SQL statement too long");
    sqlite3_stmt* statement = nullptr;
    // PERSISTENT: cached and reused many times (a hint to SQLite's allocator).
    if (sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()), SQLITE_PREPARE_PERSISTENT, &statement,
                           nullptr) != SQLITE_OK) {
      fail_with_message("cannot prepare '" + key.substr(0, 60) + "'");
    }
    cache_.emplace(key, statement);
    return statement;
  }

  void bind(sqlite3_stmt* statement, int index, const sql::Parameter& parameter) {
    int rc = SQLITE_OK;
    if (std::holds_alternative<std::nullptr_t>(parameter)) {
      rc = sqlite3_bind_null(statement, index);
    } else if (const auto* integer = std::get_if<std::int64_t>(&parameter)) {
      rc = sqlite3_bind_int64(statement, index, *integer);
    } else if (const auto* real = std::get_if<double>(&parameter)) {
      rc = sqlite3_bind_double(statement, index, *real);
    } else if (const auto* text = std::get_if<std::string_view>(&parameter)) {
      rc = sqlite3_bind_text64(statement, index, text->data(), text->size(), SQLITE_STATIC, SQLITE_UTF8);
    } else {
      const auto& blob = std::get<sql::Blob>(parameter).bytes;
      rc = sqlite3_bind_blob64(statement, index, blob.data(), blob.size(), SQLITE_STATIC);
    }
    if (rc != SQLITE_OK) fail_with_message("cannot bind parameter " + std::to_string(index));
  }

  static sql::Value column_value(sqlite3_stmt* statement, int column) {
    switch (sqlite3_column_type(statement, column)) {
      case SQLITE_INTEGER: return sqlite3_column_int64(statement, column);
      case SQLITE_FLOAT: return sqlite3_column_double(statement, column);
      case SQLITE_TEXT: {
        const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(statement, column));
        return std::string(text, static_cast<std::size_t>(sqlite3_column_bytes(statement, column)));
      }
      case SQLITE_BLOB: {
        // sqlite3_column_bytes after sqlite3_column_blob, as SQLite documents, so no conversion intervenes.
        const auto* data = static_cast<const std::uint8_t*>(sqlite3_column_blob(statement, column));
        const auto bytes = static_cast<std::size_t>(sqlite3_column_bytes(statement, column));
        return std::vector<std::uint8_t>(data, data + bytes);
      }
      default: return nullptr;
    }
  }

  std::string path_;
  sqlite3* db_ = nullptr;
  std::map<std::string, sqlite3_stmt*, std::less<>> cache_;
};

}  // namespace

std::unique_ptr<sql::Connection> open_connection(const std::string& path, bool read_only) {
  if (read_only) {
    // SQLite would say "unable to open database file"; say what is actually wrong.
    std::error_code error;
    if (!fs::exists(path, error)) throw std::runtime_error("dataset '" + path + "': no such file (opening read_only)");
  }
  return std::make_unique<SqliteConnection>(path, read_only);
}

}  // namespace pickahead::sqlite

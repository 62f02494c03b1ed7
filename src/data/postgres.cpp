#include "postgres.hpp"

#include <endian.h>
#include <libpq-fe.h>

#include <bit>
#include <cstring>
#include <map>
#include <stdexcept>

namespace pickahead::postgres {

namespace {

// Type OIDs of pg_type that the dataset's parameters and results use (stable across server versions).
constexpr Oid bool_oid = 16;
constexpr Oid bytea_oid = 17;
constexpr Oid name_oid = 19;
constexpr Oid int8_oid = 20;
constexpr Oid int2_oid = 21;
constexpr Oid int4_oid = 23;
constexpr Oid text_oid = 25;
constexpr Oid float4_oid = 700;
constexpr Oid float8_oid = 701;
constexpr Oid varchar_oid = 1043;

constexpr int binary_format = 1;

// Key of pg_advisory_xact_lock while creating or migrating the schema: 'PiKa', as SQLite's application_id.
constexpr std::int64_t schema_lock_key = 0x50694b61;

// ?1 ... ?N as $1 ... $N. The dataset's SQL has no '?' inside string literals.
std::string numbered_parameters(std::string_view sql) {
  std::string result(sql);
  for (char& c : result) {
    if (c == '?') c = '$';
  }
  return result;
}

struct ResultDeleter {
  void operator()(PGresult* result) const { PQclear(result); }
};
using Result = std::unique_ptr<PGresult, ResultDeleter>;

// A parameter in libpq's binary wire format (big-endian numbers).
struct WireParameter {
  Oid type = 0;                // 0 for NULL: the server infers the type
  std::string number;          // the big-endian bytes of an integer or real number
  const char* external = nullptr;  // text or bytes: the caller's, not copied
  int length = 0;
  // Taken only once all parameters are in place: moving a WireParameter moves `number`'s bytes.
  const char* value() const {
    if (type == 0) return nullptr;
    if (!number.empty()) return number.data();
    return external != nullptr ? external : "";  // an empty text or blob is not NULL
  }
};

WireParameter to_wire(const sql::Parameter& parameter) {
  WireParameter wire;
  const auto set_number = [&](Oid type, std::uint64_t host_order) {
    const std::uint64_t big = htobe64(host_order);
    wire.type = type;
    wire.number.assign(reinterpret_cast<const char*>(&big), sizeof big);
    wire.length = static_cast<int>(sizeof big);
  };
  if (std::holds_alternative<std::nullptr_t>(parameter)) {
    return wire;
  } else if (const auto* integer = std::get_if<std::int64_t>(&parameter)) {
    set_number(int8_oid, static_cast<std::uint64_t>(*integer));
  } else if (const auto* real = std::get_if<double>(&parameter)) {
    set_number(float8_oid, std::bit_cast<std::uint64_t>(*real));
  } else if (const auto* text = std::get_if<std::string_view>(&parameter)) {
    wire.type = text_oid;
    wire.external = text->data();
    wire.length = static_cast<int>(text->size());
  } else {
    const auto& blob = std::get<sql::Blob>(parameter).bytes;
    wire.type = bytea_oid;
    wire.external = reinterpret_cast<const char*>(blob.data());
    wire.length = static_cast<int>(blob.size());
  }
  return wire;
}

template <typename Unsigned>
Unsigned read_big_endian(const char* data) {
  Unsigned value;
  std::memcpy(&value, data, sizeof value);
  if constexpr (sizeof(Unsigned) == 8) return be64toh(value);
  if constexpr (sizeof(Unsigned) == 4) return be32toh(value);
  if constexpr (sizeof(Unsigned) == 2) return be16toh(value);
}

class PostgresConnection final : public sql::Connection {
 public:
  PostgresConnection(const std::string& uri, const std::string& display) : display_(display) {
    connection_ = PQconnectdb(uri.c_str());
    if (connection_ == nullptr) fail("cannot connect (out of memory)");
    if (PQstatus(connection_) != CONNECTION_OK) {
      const std::string message = server_message();
      PQfinish(connection_);
      connection_ = nullptr;
      fail("cannot connect (" + message + ")");
    }
    // Notices such as "table already exists, skipping" are no news to the user.
    PQsetNoticeProcessor(connection_, [](void*, const char*) {}, nullptr);
  }

  ~PostgresConnection() override { PQfinish(connection_); }

  using sql::Connection::query;
  DatasetEngine engine() const override { return DatasetEngine::postgresql; }
  const std::string& location() const override { return display_; }

  void exec(std::string_view sql, const std::string& what) override {
    const Result result(PQexec(connection_, std::string(sql).c_str()));
    check(result.get(), what);
  }

  sql::Rows query(std::string_view sql, std::span<const sql::Parameter> parameters, const std::string& what) override {
    std::vector<WireParameter> wire;
    wire.reserve(parameters.size());
    for (const auto& parameter : parameters) wire.push_back(to_wire(parameter));
    std::vector<Oid> types;
    std::vector<const char*> values;
    std::vector<int> lengths;
    std::vector<int> formats(wire.size(), binary_format);
    for (const auto& w : wire) {
      types.push_back(w.type);
      values.push_back(w.value());
      lengths.push_back(w.length);
    }
    const std::string& name = prepared(sql, types, what);
    const Result result(PQexecPrepared(connection_, name.c_str(), static_cast<int>(wire.size()), values.data(),
                                       lengths.data(), formats.data(), binary_format));
    check(result.get(), what);
    return read_rows(result.get(), what);
  }

  std::vector<std::string> table_names() override {
    const sql::Rows rows = query("SELECT CAST(tablename AS TEXT) FROM pg_catalog.pg_tables WHERE schemaname = current_schema()",
                                 {}, "cannot list the tables");
    std::vector<std::string> names;
    for (std::size_t r = 0; r < rows.size(); ++r) names.push_back(rows.text(r, 0));
    return names;
  }

  void begin(bool) override { exec("BEGIN", "cannot begin a transaction"); }
  void commit() override { exec("COMMIT", "cannot commit"); }
  void rollback() noexcept override {
    if (PQtransactionStatus(connection_) != PQTRANS_IDLE) PQclear(PQexec(connection_, "ROLLBACK"));
  }

  void lock_for_schema_change() override {
    // exec: the function returns void, which has no value to read.
    exec("SELECT pg_advisory_xact_lock(" + std::to_string(schema_lock_key) + ")", "cannot lock the schema");
  }

  void finish_open(bool read_only) override {
    // The server enforces read-only too, not only Dataset's checks.
    if (read_only) exec("SET SESSION CHARACTERISTICS AS TRANSACTION READ ONLY", "cannot make the session read-only");
  }

  StorageBytes storage_bytes() override {
    const sql::Rows rows = query(
        "SELECT CAST(COALESCE(sum(pg_total_relation_size(c.oid)), 0) AS BIGINT) FROM pg_catalog.pg_class c "
        "JOIN pg_catalog.pg_namespace n ON n.oid = c.relnamespace "
        "WHERE n.nspname = current_schema() AND c.relkind = 'r' "
        "AND c.relname IN ('meta', 'episodes', 'images', 'actions', 'models')",
        {}, "cannot measure the tables");
    return {static_cast<std::uint64_t>(rows.int64(0, 0)), 0};
  }

 private:
  std::string server_message() const {
    std::string message = PQerrorMessage(connection_);
    while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
    return message;
  }

  void check(const PGresult* result, const std::string& what) const {
    const ExecStatusType status = PQresultStatus(result);
    if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) return;
    std::string message = result != nullptr ? PQresultErrorMessage(result) : "";
    if (message.empty()) message = server_message();
    while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
    fail(what + ": " + message);
  }

  // Prepared once per statement text and parameter types, then reused.
  const std::string& prepared(std::string_view sql, const std::vector<Oid>& types, const std::string& what) {
    std::string key(sql);
    for (const Oid type : types) {
      key += '|';
      key += std::to_string(type);
    }
    if (auto found = statements_.find(key); found != statements_.end()) return found->second;
    std::string name = "pickahead_" + std::to_string(statements_.size());
    const Result result(PQprepare(connection_, name.c_str(), numbered_parameters(sql).c_str(),
                                  static_cast<int>(types.size()), types.data()));
    check(result.get(), what + " (preparing)");
    return statements_.emplace(std::move(key), std::move(name)).first->second;
  }

  sql::Rows read_rows(const PGresult* result, const std::string& what) const {
    sql::Rows rows;
    const int columns = PQnfields(result);
    for (int r = 0; r < PQntuples(result); ++r) {
      std::vector<sql::Value> row;
      row.reserve(static_cast<std::size_t>(columns));
      for (int c = 0; c < columns; ++c) row.push_back(read_value(result, r, c, what));
      rows.add_row(std::move(row));
    }
    return rows;
  }

  sql::Value read_value(const PGresult* result, int row, int column, const std::string& what) const {
    if (PQgetisnull(result, row, column)) return nullptr;
    const char* data = PQgetvalue(result, row, column);
    const auto length = static_cast<std::size_t>(PQgetlength(result, row, column));
    const Oid type = PQftype(result, column);
    switch (type) {
      case bool_oid: return static_cast<std::int64_t>(data[0] != 0);
      case int2_oid: return static_cast<std::int64_t>(static_cast<std::int16_t>(read_big_endian<std::uint16_t>(data)));
      case int4_oid: return static_cast<std::int64_t>(static_cast<std::int32_t>(read_big_endian<std::uint32_t>(data)));
      case int8_oid: return static_cast<std::int64_t>(read_big_endian<std::uint64_t>(data));
      case float4_oid: return static_cast<double>(std::bit_cast<float>(read_big_endian<std::uint32_t>(data)));
      case float8_oid: return std::bit_cast<double>(read_big_endian<std::uint64_t>(data));
      case text_oid:
      case varchar_oid:
      case name_oid: return std::string(data, length);
      case bytea_oid: return std::vector<std::uint8_t>(data, data + length);
      default:
        fail(what + ": column " + std::string(PQfname(result, column)) + " has type OID " + std::to_string(type) +
             ", which the dataset does not read (cast it to BIGINT, DOUBLE PRECISION, TEXT or BYTEA)");
    }
  }

  std::string display_;
  PGconn* connection_ = nullptr;
  std::map<std::string, std::string, std::less<>> statements_;  // key: SQL and parameter types
};

}  // namespace

std::unique_ptr<sql::Connection> open_connection(const std::string& uri, const std::string& display) {
  return std::make_unique<PostgresConnection>(uri, display);
}

}  // namespace pickahead::postgres

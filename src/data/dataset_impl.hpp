#pragma once
// What the files of Dataset (dataset.cpp, dataset_schema.cpp, dataset_images.cpp, dataset_actions.cpp,
// dataset_models.cpp) share: the connection and its state (Dataset::Impl) and the image rows' encoding.
// Internal to src/data.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pickahead/data/dataset.hpp"
#include "sql.hpp"

namespace pickahead {

namespace dataset_storage {

// An image ready to insert: PNG encoding is done before the transaction starts, so the write lock is
// held only for the inserts.
struct EncodedImage {
  const OrthographicImage* image = nullptr;
  std::vector<std::uint8_t> png;
};

EncodedImage encode_image(const OrthographicImage& image);

}  // namespace dataset_storage

struct Dataset::Impl {
  Impl(std::unique_ptr<sql::Connection> connection, bool read_only_)
      : db(std::move(connection)), read_only(read_only_) {}

  std::unique_ptr<sql::Connection> db;
  bool read_only;
  int schema_version = 0;  // as found (1 may stay 1 when opened read_only)

  void require_writable(const char* operation) const {
    if (read_only) db->fail(std::string("opened read_only, cannot ") + operation);
  }

  std::optional<std::string> meta_value(const std::string& key) const {
    const sql::Rows rows = db->query("SELECT value FROM meta WHERE key = ?1", {std::string_view(key)}, "cannot read meta");
    if (rows.empty()) return std::nullopt;
    return rows.text(0, 0);
  }

  // dataset_schema.cpp: a new database's schema; version 1 -> 2: the models table; the tables and version
  // as found.
  void create_schema();
  void migrate();
  void validate_schema();

  // dataset_images.cpp
  std::int64_t insert_image(const dataset_storage::EncodedImage& encoded);

  // Inside a write transaction; image ids already resolved.
  std::int64_t insert_action(const ActionRecord& r, std::int64_t before_id, std::int64_t after_id);

  bool has_row(const char* sql, std::int64_t id) const {
    return !db->query(sql, {id}, "cannot look up id " + std::to_string(id)).empty();
  }

  std::int64_t scalar(const char* sql) const {
    const sql::Rows rows = db->query(sql, {}, std::string("cannot run '") + sql + "'");
    return rows.empty() ? 0 : rows.int64(0, 0);
  }

  bool has_models_table() const { return schema_version >= 2; }
};

}  // namespace pickahead

#include "pickahead/data/dataset.hpp"

#include <optional>
#include <stdexcept>
#include <string_view>

#include "dataset_impl.hpp"
#include "postgres.hpp"
#include "sql.hpp"
#include "sqlite.hpp"

namespace pickahead {

namespace {

using sql::Rows;
using sql::Transaction;

}  // namespace

Dataset::Dataset(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Dataset::Dataset(Dataset&&) noexcept = default;
Dataset& Dataset::operator=(Dataset&&) noexcept = default;
Dataset::~Dataset() = default;

Dataset Dataset::open(const std::string& location_text, OpenMode mode) {
  const DatasetLocation location = DatasetLocation::parse(location_text);
  const bool read_only = mode == OpenMode::read_only;
  std::unique_ptr<sql::Connection> connection =
      location.engine == DatasetEngine::sqlite ? sqlite::open_connection(location.target, read_only)
                                               : postgres::open_connection(location.target, location.display);
  auto impl = std::make_unique<Impl>(std::move(connection), read_only);
  sql::Connection& db = *impl->db;
  // Look before writing anything: a database that is someone else's must be left exactly as it was.
  if (db.table_names().empty() && !read_only) {
    db.prepare_new_database();
    impl->create_schema();
  }
  impl->validate_schema();
  if (!read_only && impl->schema_version < dataset_schema_version) {
    impl->migrate();
    impl->validate_schema();
  }
  db.finish_open(read_only);
  return Dataset(std::move(impl));
}

const std::string& Dataset::path() const { return impl_->db->location(); }
DatasetEngine Dataset::engine() const { return impl_->db->engine(); }
bool Dataset::read_only() const { return impl_->read_only; }

void Dataset::set_collection_config(const nlohmann::json& config) {
  impl_->require_writable("set the collection config");
  Transaction transaction(*impl_->db, true);
  const std::string text = config.dump();
  impl_->db->query("INSERT INTO meta (key, value) VALUES ('collection_config', ?1) "
                   "ON CONFLICT (key) DO UPDATE SET value = excluded.value",
                   {std::string_view(text)}, "cannot write meta collection_config");
  transaction.commit();
}

nlohmann::json Dataset::collection_config() const {
  const std::optional<std::string> text = impl_->meta_value("collection_config");
  if (!text) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(*text);
  } catch (const nlohmann::json::exception& error) {
    impl_->db->fail(std::string("meta collection_config is not JSON (") + error.what() + ")");
  }
}

std::optional<std::string> Dataset::meta_value(const std::string& key) const { return impl_->meta_value(key); }

DatasetStats Dataset::stats() const {
  DatasetStats stats;
  {
    // One read transaction: the counts and the per-primitive numbers describe the same snapshot even
    // while another process is writing.
    Transaction transaction(*impl_->db, false);
    const Rows counts = impl_->db->query(
        "SELECT (SELECT count(*) FROM episodes), (SELECT count(*) FROM actions), (SELECT count(*) FROM images)", {},
        "cannot count rows");
    stats.episodes = counts.int64(0, 0);
    stats.actions = counts.int64(0, 1);
    stats.images = counts.int64(0, 2);
    const Rows per_primitive = impl_->db->query(
        "SELECT primitive, count(*), CAST(sum(refused_collision) AS BIGINT), avg(reward) FROM actions "
        "GROUP BY primitive",
        {}, "cannot compute per-primitive statistics");
    for (std::size_t r = 0; r < per_primitive.size(); ++r) {
      const int index = per_primitive.integer(r, 0);
      if (index < 0 || index >= primitive_count) continue;  // the CHECK constraint rules this out
      PrimitiveStats& p = stats.per_primitive[static_cast<std::size_t>(index)];
      p.attempts = per_primitive.int64(r, 1);
      p.refused = per_primitive.int64(r, 2);
      p.mean_reward = per_primitive.real(r, 3);
    }
    transaction.commit();
  }
  const auto bytes = impl_->db->storage_bytes();
  stats.database_file_bytes = bytes.main;
  stats.wal_file_bytes = bytes.log;
  return stats;
}

std::string Dataset::integrity_check() const {
  std::vector<std::string> problems = impl_->db->engine_integrity_problems();
  // What the foreign keys guarantee, checked independently of the engine.
  const Rows orphans = impl_->db->query(
      "SELECT a.id, CASE WHEN e.id IS NULL THEN 1 ELSE 0 END, CASE WHEN b.id IS NULL THEN 1 ELSE 0 END, "
      "CASE WHEN f.id IS NULL THEN 1 ELSE 0 END "
      "FROM actions a LEFT JOIN episodes e ON e.id = a.episode_id LEFT JOIN images b ON b.id = a.image_before_id "
      "LEFT JOIN images f ON f.id = a.image_after_id WHERE e.id IS NULL OR b.id IS NULL OR f.id IS NULL "
      "ORDER BY a.id",
      {}, "cannot check the actions' references");
  for (std::size_t r = 0; r < orphans.size(); ++r) {
    const std::string action = "action " + std::to_string(orphans.int64(r, 0));
    if (orphans.int64(r, 1) != 0) problems.push_back(action + " refers to a missing episode");
    if (orphans.int64(r, 2) != 0) problems.push_back(action + " refers to a missing before image");
    if (orphans.int64(r, 3) != 0) problems.push_back(action + " refers to a missing after image");
  }
  if (problems.empty()) return "ok";
  std::string text = problems.front();
  for (std::size_t k = 1; k < problems.size(); ++k) text.append("\n").append(problems[k]);
  return text;
}

}  // namespace pickahead

// The models table: models that trainers publish for collectors (schema version 2).
#include <stdexcept>
#include <string_view>

#include "dataset_impl.hpp"

namespace pickahead {

namespace {

using sql::Rows;
using sql::Transaction;

PublishedModel read_model(const Rows& rows, std::size_t r, const sql::Connection& db) {
  PublishedModel m;
  m.id = rows.int64(r, 0);
  m.name = rows.text(r, 1);
  m.trained_on_actions = rows.int64(r, 2);
  try {
    m.metadata = nlohmann::json::parse(rows.text(r, 3));
  } catch (const nlohmann::json::exception& error) {
    db.fail("model " + std::to_string(m.id) + ": metadata is not JSON (" + error.what() + ")");
  }
  m.created_at = rows.text(r, 4);
  return m;
}

constexpr const char* model_columns = "id, name, trained_on_actions, metadata, created_at";

}  // namespace

std::int64_t Dataset::publish_model(const std::string& name, std::int64_t trained_on_actions,
                                    const nlohmann::json& metadata, std::span<const std::uint8_t> bytes) {
  impl_->require_writable("publish a model");
  if (name.empty()) throw std::invalid_argument("publish_model: the name is empty");
  if (trained_on_actions < 0) {
    throw std::invalid_argument("publish_model: trained_on_actions must be >= 0, got " +
                                std::to_string(trained_on_actions));
  }
  const std::string metadata_text = metadata.dump();
  Transaction transaction(*impl_->db, true);
  const Rows rows = impl_->db->query(
      "INSERT INTO models (name, trained_on_actions, metadata, data) VALUES (?1, ?2, ?3, ?4) RETURNING id",
      {std::string_view(name), trained_on_actions, std::string_view(metadata_text), sql::Blob{bytes}},
      "cannot publish model '" + name + "'");
  transaction.commit();
  return rows.int64(0, 0);
}

std::optional<PublishedModel> Dataset::latest_model(const std::string& name) const {
  if (!impl_->has_models_table()) return std::nullopt;
  const Rows rows = impl_->db->query(std::string("SELECT ") + model_columns +
                                         " FROM models WHERE name = ?1 ORDER BY id DESC LIMIT 1",
                                     {std::string_view(name)}, "cannot read models");
  if (rows.empty()) return std::nullopt;
  return read_model(rows, 0, *impl_->db);
}

std::vector<PublishedModel> Dataset::published_models() const {
  std::vector<PublishedModel> result;
  if (!impl_->has_models_table()) return result;
  const Rows rows =
      impl_->db->query(std::string("SELECT ") + model_columns + " FROM models ORDER BY id", {}, "cannot read models");
  for (std::size_t r = 0; r < rows.size(); ++r) result.push_back(read_model(rows, r, *impl_->db));
  return result;
}

std::vector<std::uint8_t> Dataset::model_bytes(std::int64_t id) const {
  const std::string name = "model " + std::to_string(id);
  if (!impl_->has_models_table()) impl_->db->fail(name + " does not exist (schema version 1 has no models)");
  const Rows rows = impl_->db->query("SELECT data FROM models WHERE id = ?1", {id}, "cannot read " + name);
  if (rows.empty()) impl_->db->fail(name + " does not exist");
  return rows.blob(0, 0);
}

}  // namespace pickahead

#include "pickahead/data/dataset.hpp"

#include <cmath>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string_view>

#include "pickahead/image/png_codec.hpp"
#include "sqlite.hpp"

#ifndef PICKAHEAD_VERSION
#define PICKAHEAD_VERSION "unknown"
#endif

namespace pickahead {

namespace {

namespace fs = std::filesystem;
using sqlite::ResetGuard;
using sqlite::Statement;
using sqlite::Transaction;

// 'PiKa' in the file header (PRAGMA application_id), so that tools such as file(1) can tell a pickahead
// dataset from other SQLite files without reading tables.
constexpr std::int32_t application_id = 0x50694b61;

// Writers wait this long for another process's write lock before failing with "database is locked".
constexpr int busy_timeout_ms = 10000;

constexpr std::string_view tables_needed[] = {"meta", "episodes", "images", "actions"};

// The schema of version 1 (docs/dataset.md describes every column). Timestamps are ISO 8601 UTC with
// milliseconds, filled in by SQLite so that all rows use the same clock and format.
constexpr const char* schema_sql = R"sql(
CREATE TABLE meta (
  key   TEXT PRIMARY KEY NOT NULL,
  value TEXT NOT NULL
);
CREATE TABLE episodes (
  id           INTEGER PRIMARY KEY,
  object_set   TEXT NOT NULL,
  object_count INTEGER NOT NULL CHECK (object_count >= 0),
  seed         INTEGER NOT NULL,
  policy       TEXT NOT NULL,
  started_at   TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE TABLE images (
  id                     INTEGER PRIMARY KEY,
  width                  INTEGER NOT NULL CHECK (width > 0),
  height                 INTEGER NOT NULL CHECK (height > 0),
  pixel_density_px_per_m REAL NOT NULL,
  depth_min_m            REAL NOT NULL,
  depth_max_m            REAL NOT NULL,
  camera_x               REAL NOT NULL,
  camera_y               REAL NOT NULL,
  camera_z               REAL NOT NULL,
  camera_a               REAL NOT NULL,
  data                   BLOB NOT NULL
);
CREATE TABLE actions (
  id                INTEGER PRIMARY KEY,
  episode_id        INTEGER NOT NULL REFERENCES episodes (id),
  step              INTEGER NOT NULL CHECK (step >= 0),
  bin               INTEGER NOT NULL,
  x                 REAL NOT NULL,
  y                 REAL NOT NULL,
  z                 REAL NOT NULL,
  a                 REAL NOT NULL,
  primitive         INTEGER NOT NULL CHECK (primitive BETWEEN 0 AND 5),
  reward            REAL NOT NULL,
  estimated_reward  REAL,
  estimated_sigma   REAL,
  final_opening_m   REAL NOT NULL,
  refused_collision INTEGER NOT NULL CHECK (refused_collision IN (0, 1)),
  objects_moved     INTEGER NOT NULL,
  objects_lost      INTEGER NOT NULL,
  physics_reset     INTEGER NOT NULL CHECK (physics_reset IN (0, 1)),
  action_time_s     REAL NOT NULL,
  robot_time_s      REAL NOT NULL,
  policy            TEXT NOT NULL,
  epsilon           REAL,
  image_before_id   INTEGER NOT NULL REFERENCES images (id),
  image_after_id    INTEGER NOT NULL REFERENCES images (id),
  created_at        TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
-- Serves lookups by episode (its first column) and keeps steps unique within an episode.
CREATE UNIQUE INDEX actions_episode_step ON actions (episode_id, step);
CREATE INDEX actions_primitive ON actions (primitive);
)sql";

// The action columns in the order read_action expects them.
constexpr const char* action_columns =
    "id, episode_id, step, bin, x, y, z, a, primitive, reward, estimated_reward, estimated_sigma, "
    "final_opening_m, refused_collision, objects_moved, objects_lost, physics_reset, action_time_s, robot_time_s, "
    "policy, epsilon, image_before_id, image_after_id, created_at";

// An image ready to insert: PNG encoding is done before the transaction starts, so the write lock is
// held only for the inserts.
struct EncodedImage {
  const OrthographicImage* image = nullptr;
  std::vector<std::uint8_t> png;
};

EncodedImage encode_image(const OrthographicImage& image) {
  if (image.empty()) throw std::invalid_argument("dataset: cannot store an empty image");
  // With the same text chunks as write_depth_png, so that a blob saved to a file (e.g. sqlite3's
  // writefile()) reads back with read_depth_png. The columns stay authoritative.
  return {&image, encode_depth_png(image)};
}

void require_finite(double value, const char* field) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(std::string("action record: ") + field + " must be finite, got " +
                                std::to_string(value));
  }
}

void require_finite(const std::optional<double>& value, const char* field) {
  if (value) require_finite(*value, field);
}

// NaN would be stored as NULL by SQLite (and then fail NOT NULL with a vague message, or turn a nullable
// estimate into "no estimate"), so numbers are checked here, naming the field.
void validate(const ActionRecord& record) {
  if (record.step < 0) {
    throw std::invalid_argument("action record: step must be >= 0, got " + std::to_string(record.step));
  }
  require_finite(record.action.pose.x, "action.pose.x");
  require_finite(record.action.pose.y, "action.pose.y");
  require_finite(record.action.pose.z, "action.pose.z");
  require_finite(record.action.pose.a, "action.pose.a");
  if (index_of(record.action.primitive) < 0 || index_of(record.action.primitive) >= primitive_count) {
    throw std::invalid_argument("action record: primitive index " + std::to_string(index_of(record.action.primitive)) +
                                " is not in 0.." + std::to_string(primitive_count - 1));
  }
  require_finite(record.outcome.reward, "outcome.reward");
  require_finite(record.outcome.final_opening_m, "outcome.final_opening_m");
  require_finite(record.outcome.robot_time_s, "outcome.robot_time_s");
  require_finite(record.cumulative_robot_time_s, "cumulative_robot_time_s");
  require_finite(record.estimated_reward, "estimated_reward");
  require_finite(record.estimated_sigma, "estimated_sigma");
  require_finite(record.epsilon, "epsilon");
  if (record.estimated_sigma && *record.estimated_sigma < 0.0) {
    throw std::invalid_argument("action record: estimated_sigma must be >= 0, got " +
                                std::to_string(*record.estimated_sigma));
  }
  if (record.epsilon && (*record.epsilon < 0.0 || *record.epsilon > 1.0)) {
    throw std::invalid_argument("action record: epsilon must be in [0, 1], got " + std::to_string(*record.epsilon));
  }
}

std::uint64_t file_size_or_zero(const std::string& path) {
  std::error_code error;
  const auto size = fs::file_size(path, error);
  return error ? 0 : static_cast<std::uint64_t>(size);
}

}  // namespace

struct Dataset::Impl {
  Impl(const std::string& path, int flags, bool read_only_) : db(path, flags), read_only(read_only_) {}

  sqlite::Connection db;
  bool read_only;
  // Statements reused by every call, prepared on first use. mutable: preparing is no logical change.
  mutable std::unique_ptr<Statement> insert_image_statement;
  mutable std::unique_ptr<Statement> insert_action_statement;
  mutable std::unique_ptr<Statement> select_image_statement;
  mutable std::unique_ptr<Statement> image_exists_statement;
  mutable std::unique_ptr<Statement> episode_exists_statement;

  Statement& cached(std::unique_ptr<Statement>& slot, const char* sql) const {
    if (!slot) slot = std::make_unique<Statement>(db, sql, true);
    return *slot;
  }

  void require_writable(const char* operation) const {
    if (read_only) db.fail_plain(std::string("opened read_only, cannot ") + operation);
  }

  // The first read of the file: this is where SQLite notices that a file is not a database at all.
  std::set<std::string> table_names() {
    std::set<std::string> names;
    sqlite3_stmt* statement = nullptr;
    int rc = sqlite3_prepare_v2(db.get(), "SELECT name FROM sqlite_master WHERE type = 'table'", -1, &statement,
                                nullptr);
    while (rc == SQLITE_OK || rc == SQLITE_ROW) {
      rc = sqlite3_step(statement);
      if (rc == SQLITE_ROW) {
        const unsigned char* name = sqlite3_column_text(statement, 0);
        if (name != nullptr) names.insert(reinterpret_cast<const char*>(name));
      }
    }
    if (rc != SQLITE_DONE) {
      const std::string message = sqlite3_errmsg(db.get());
      sqlite3_finalize(statement);
      switch (rc & 0xff) {
        case SQLITE_NOTADB: db.fail_plain("not a SQLite database (" + message + ")");
        case SQLITE_CORRUPT: db.fail_plain("damaged SQLite database (" + message + ")");
        default: db.fail_plain("cannot read (" + message + ")");
      }
    }
    sqlite3_finalize(statement);
    return names;
  }

  void create_schema() {
    Transaction transaction(db, Transaction::Kind::write);
    // Another process may have created the schema between our first look and the write lock.
    if (!table_names().empty()) return;
    db.exec(schema_sql, "cannot create the schema");
    db.exec(("PRAGMA application_id = " + std::to_string(application_id)).c_str(), "cannot set application_id");
    Statement insert(db,
                     "INSERT INTO meta (key, value) VALUES ('schema_version', ?1), "
                     "('created_at', strftime('%Y-%m-%dT%H:%M:%fZ', 'now')), ('pickahead_version', ?2), "
                     "('collection_config', '{}')");
    insert.bind(1, std::to_string(dataset_schema_version)).bind(2, std::string_view(PICKAHEAD_VERSION));
    insert.run("cannot write meta");
    transaction.commit();
  }

  void validate_schema() {
    const std::set<std::string> names = table_names();
    if (names.empty()) db.fail_plain("not a pickahead dataset (the database has no tables)");
    for (const std::string_view table : tables_needed) {
      if (names.count(std::string(table)) == 0) {
        db.fail_plain("not a pickahead dataset (no table '" + std::string(table) + "')");
      }
    }
    const std::optional<std::string> version = meta_value("schema_version");
    if (!version) db.fail_plain("not a pickahead dataset (meta has no schema_version)");
    if (*version != std::to_string(dataset_schema_version)) {
      db.fail_plain("schema_version " + *version + " is not supported (this build reads version " +
                    std::to_string(dataset_schema_version) + ")");
    }
  }

  std::optional<std::string> meta_value(const std::string& key) const {
    Statement select(db, "SELECT value FROM meta WHERE key = ?1");
    select.bind(1, key);
    if (!select.step("cannot read meta")) return std::nullopt;
    return select.text(0);
  }

  bool has_row(std::unique_ptr<Statement>& slot, const char* sql, std::int64_t id) const {
    Statement& select = cached(slot, sql);
    ResetGuard reset(select);
    select.bind(1, id);
    return select.step("cannot look up id " + std::to_string(id));
  }
  bool image_exists(std::int64_t id) const {
    return has_row(image_exists_statement, "SELECT 1 FROM images WHERE id = ?1", id);
  }
  bool episode_exists(std::int64_t id) const {
    return has_row(episode_exists_statement, "SELECT 1 FROM episodes WHERE id = ?1", id);
  }

  // Inside a write transaction.
  std::int64_t insert_image(const EncodedImage& encoded) {
    Statement& insert = cached(insert_image_statement,
                               "INSERT INTO images (width, height, pixel_density_px_per_m, depth_min_m, depth_max_m, "
                               "camera_x, camera_y, camera_z, camera_a, data) "
                               "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)");
    ResetGuard reset(insert);
    const OrthographicImage& image = *encoded.image;
    const CameraPose& camera = image.camera();
    insert.bind(1, image.width()).bind(2, image.height()).bind(3, image.pixel_density());
    insert.bind(4, image.depth_min_m()).bind(5, image.depth_max_m());
    insert.bind(6, camera.x).bind(7, camera.y).bind(8, camera.z).bind(9, camera.a);
    insert.bind_blob(10, encoded.png.data(), encoded.png.size());
    insert.run("cannot insert image");
    return sqlite3_last_insert_rowid(db.get());
  }

  // Inside a write transaction; image ids already resolved.
  std::int64_t insert_action(const ActionRecord& r, std::int64_t before_id, std::int64_t after_id) {
    Statement& insert = cached(insert_action_statement,
                               "INSERT INTO actions (episode_id, step, bin, x, y, z, a, primitive, reward, "
                               "estimated_reward, estimated_sigma, final_opening_m, refused_collision, objects_moved, "
                               "objects_lost, physics_reset, action_time_s, robot_time_s, policy, epsilon, "
                               "image_before_id, image_after_id) "
                               "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, "
                               "?18, ?19, ?20, ?21, ?22)");
    ResetGuard reset(insert);
    insert.bind(1, r.episode_id).bind(2, r.step).bind(3, r.action.bin);
    insert.bind(4, r.action.pose.x).bind(5, r.action.pose.y).bind(6, r.action.pose.z).bind(7, r.action.pose.a);
    insert.bind(8, index_of(r.action.primitive)).bind(9, r.outcome.reward);
    insert.bind(10, r.estimated_reward).bind(11, r.estimated_sigma).bind(12, r.outcome.final_opening_m);
    insert.bind(13, r.outcome.refused_collision ? 1 : 0).bind(14, r.outcome.objects_moved_to_other_bin);
    insert.bind(15, r.outcome.objects_lost).bind(16, r.outcome.physics_reset ? 1 : 0);
    insert.bind(17, r.outcome.robot_time_s).bind(18, r.cumulative_robot_time_s);
    insert.bind(19, std::string_view(r.policy)).bind(20, r.epsilon);
    insert.bind(21, before_id).bind(22, after_id);
    insert.run("cannot insert action (episode " + std::to_string(r.episode_id) + ", step " + std::to_string(r.step) +
               ")");
    return sqlite3_last_insert_rowid(db.get());
  }

  std::int64_t scalar(const char* sql) const {
    Statement select(db, sql);
    if (!select.step(std::string("cannot run '") + sql + "'")) return 0;
    return select.int64(0);
  }
};

namespace {

ActionRecord read_action(const Statement& s) {
  ActionRecord r;
  r.id = s.int64(0);
  r.episode_id = s.int64(1);
  r.step = s.integer(2);
  r.action.bin = s.integer(3);
  r.action.pose = {s.real(4), s.real(5), s.real(6), s.real(7)};
  r.action.primitive = primitive_from_index(s.integer(8));
  r.outcome.reward = s.real(9);
  r.estimated_reward = s.optional_real(10);
  r.estimated_sigma = s.optional_real(11);
  r.outcome.final_opening_m = s.real(12);
  r.outcome.refused_collision = s.integer(13) != 0;
  r.outcome.objects_moved_to_other_bin = s.integer(14);
  r.outcome.objects_lost = s.integer(15);
  r.outcome.physics_reset = s.integer(16) != 0;
  r.outcome.robot_time_s = s.real(17);
  r.cumulative_robot_time_s = s.real(18);
  r.policy = s.text(19);
  r.epsilon = s.optional_real(20);
  r.image_before_id = s.int64(21);
  r.image_after_id = s.int64(22);
  r.created_at = s.text(23);
  return r;
}

}  // namespace

Dataset::Dataset(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Dataset::Dataset(Dataset&&) noexcept = default;
Dataset& Dataset::operator=(Dataset&&) noexcept = default;
Dataset::~Dataset() = default;

Dataset Dataset::open(const std::string& path, OpenMode mode) {
  const bool read_only = mode == OpenMode::read_only;
  if (read_only) {
    // SQLite would say "unable to open database file"; say what is actually wrong.
    std::error_code error;
    if (!fs::exists(path, error)) throw std::runtime_error("dataset '" + path + "': no such file (opening read_only)");
  }
  const int flags = read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  auto impl = std::make_unique<Impl>(path, flags, read_only);
  sqlite::Connection& db = impl->db;
  sqlite3_busy_timeout(db.get(), busy_timeout_ms);

  // Look before writing anything: a file that is someone else's must be left exactly as it was.
  if (impl->table_names().empty() && !read_only) {
    // WAL cannot be switched on inside a transaction, so before the schema; it is stored in the file.
    db.exec("PRAGMA journal_mode = WAL", "cannot switch to WAL mode");
    impl->create_schema();
  }
  impl->validate_schema();
  if (!read_only) {
    // Already WAL when we created the file; this converts a copy that was switched back (e.g. by a tool).
    Statement journal(db, "PRAGMA journal_mode = WAL");
    const std::string journal_mode = journal.step("cannot switch to WAL mode") ? journal.text(0) : "";
    if (journal_mode != "wal") db.fail_plain("cannot switch to WAL mode (journal_mode is '" + journal_mode + "')");
  }
  // NORMAL in WAL mode: a commit survives a killed process (the WAL is in the OS cache) and the file is
  // never corrupted; only a power loss may undo the last commits. FULL would fsync every action.
  db.exec("PRAGMA synchronous = NORMAL", "cannot set synchronous");
  db.exec("PRAGMA foreign_keys = ON", "cannot enable foreign keys");
  return Dataset(std::move(impl));
}

const std::string& Dataset::path() const { return impl_->db.path(); }
bool Dataset::read_only() const { return impl_->read_only; }

void Dataset::set_collection_config(const nlohmann::json& config) {
  impl_->require_writable("set the collection config");
  Transaction transaction(impl_->db, Transaction::Kind::write);
  Statement upsert(impl_->db, "INSERT OR REPLACE INTO meta (key, value) VALUES ('collection_config', ?1)");
  upsert.bind(1, config.dump());
  upsert.run("cannot write meta collection_config");
  transaction.commit();
}

nlohmann::json Dataset::collection_config() const {
  const std::optional<std::string> text = impl_->meta_value("collection_config");
  if (!text) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(*text);
  } catch (const nlohmann::json::exception& error) {
    impl_->db.fail_plain(std::string("meta collection_config is not JSON (") + error.what() + ")");
  }
}

std::optional<std::string> Dataset::meta_value(const std::string& key) const { return impl_->meta_value(key); }

std::int64_t Dataset::begin_episode(const EpisodeInfo& info) {
  impl_->require_writable("begin an episode");
  if (info.object_count < 0) {
    throw std::invalid_argument("episode: object_count must be >= 0, got " + std::to_string(info.object_count));
  }
  Transaction transaction(impl_->db, Transaction::Kind::write);
  Statement insert(impl_->db, "INSERT INTO episodes (object_set, object_count, seed, policy) VALUES (?1, ?2, ?3, ?4)");
  // SQLite integers are signed 64 bit; the seed keeps its bits (modular conversion, exact both ways).
  insert.bind(1, std::string_view(info.object_set)).bind(2, info.object_count);
  insert.bind(3, static_cast<std::int64_t>(info.seed)).bind(4, std::string_view(info.policy));
  insert.run("cannot insert episode");
  const std::int64_t id = sqlite3_last_insert_rowid(impl_->db.get());
  transaction.commit();
  return id;
}

std::vector<Episode> Dataset::episodes() const {
  Statement select(impl_->db,
                   "SELECT id, object_set, object_count, seed, policy, started_at FROM episodes ORDER BY id");
  std::vector<Episode> result;
  while (select.step("cannot read episodes")) {
    Episode episode;
    episode.id = select.int64(0);
    episode.info.object_set = select.text(1);
    episode.info.object_count = select.integer(2);
    episode.info.seed = static_cast<std::uint64_t>(select.int64(3));
    episode.info.policy = select.text(4);
    episode.started_at = select.text(5);
    result.push_back(std::move(episode));
  }
  return result;
}

std::int64_t Dataset::store_image(const OrthographicImage& image) {
  impl_->require_writable("store an image");
  const EncodedImage encoded = encode_image(image);
  Transaction transaction(impl_->db, Transaction::Kind::write);
  const std::int64_t id = impl_->insert_image(encoded);
  transaction.commit();
  return id;
}

OrthographicImage Dataset::load_image(std::int64_t id) const {
  Statement& select = impl_->cached(impl_->select_image_statement,
                                    "SELECT width, height, pixel_density_px_per_m, depth_min_m, depth_max_m, camera_x, "
                                    "camera_y, camera_z, camera_a, data FROM images WHERE id = ?1");
  ResetGuard reset(select);
  select.bind(1, id);
  const std::string name = "image " + std::to_string(id);
  if (!select.step("cannot read " + name)) impl_->db.fail_plain(name + " does not exist");
  OrthographicImage image;
  try {
    image = OrthographicImage(select.integer(0), select.integer(1), select.real(2), select.real(3), select.real(4),
                              CameraPose{select.real(5), select.real(6), select.real(7), select.real(8)});
  } catch (const std::invalid_argument& error) {
    impl_->db.fail_plain(name + " has bad geometry: " + error.what());
  }
  const std::span<const std::uint8_t> png = select.blob(9);
  try {
    image.from_u16(decode_grey16_png(png, image.width(), image.height()).values);
  } catch (const std::runtime_error& error) {
    impl_->db.fail_plain(name + ": data does not decode: " + error.what());
  }
  return image;
}

RecordedIds Dataset::record_action(const ActionRecord& record, const ImageInput& before, const ImageInput& after) {
  impl_->require_writable("record an action");
  validate(record);
  // Encode outside the transaction (the slow part), so other writers wait only for the inserts.
  std::optional<EncodedImage> before_png;
  std::optional<EncodedImage> after_png;
  if (!before.is_stored()) before_png = encode_image(before.image());
  // One object passed for both sides (e.g. after a physics reset) is stored once.
  const bool after_is_before = !before.is_stored() && !after.is_stored() && &before.image() == &after.image();
  if (!after.is_stored() && !after_is_before) after_png = encode_image(after.image());

  Transaction transaction(impl_->db, Transaction::Kind::write);
  if (!impl_->episode_exists(record.episode_id)) {
    impl_->db.fail_plain("cannot record action: episode " + std::to_string(record.episode_id) + " does not exist");
  }
  for (const ImageInput* input : {&before, &after}) {
    if (input->is_stored() && !impl_->image_exists(input->stored_id())) {
      impl_->db.fail_plain("cannot record action: image " + std::to_string(input->stored_id()) + " does not exist");
    }
  }
  RecordedIds ids;
  ids.image_before_id = before_png ? impl_->insert_image(*before_png) : before.stored_id();
  ids.image_after_id = after_is_before ? ids.image_before_id
                       : after_png     ? impl_->insert_image(*after_png)
                                       : after.stored_id();
  ids.action_id = impl_->insert_action(record, ids.image_before_id, ids.image_after_id);
  transaction.commit();
  return ids;
}

std::int64_t Dataset::record_action(const ActionRecord& record) {
  return record_action(record, ImageInput(record.image_before_id), ImageInput(record.image_after_id)).action_id;
}

std::vector<ActionRecord> Dataset::actions(const ActionFilter& filter) const {
  // Only the conditions in use, so that SQLite can pick the matching index.
  std::string sql = std::string("SELECT ") + action_columns + " FROM actions";
  std::vector<std::string> conditions;
  if (filter.episode_id) conditions.emplace_back("episode_id = ?1");
  if (filter.primitive) conditions.emplace_back("primitive = ?2");
  for (std::size_t k = 0; k < conditions.size(); ++k) sql += (k == 0 ? " WHERE " : " AND ") + conditions[k];
  sql += " ORDER BY id";
  Statement select(impl_->db, sql);
  if (filter.episode_id) select.bind(1, *filter.episode_id);
  if (filter.primitive) select.bind(2, index_of(*filter.primitive));
  std::vector<ActionRecord> result;
  while (select.step("cannot read actions")) result.push_back(read_action(select));
  return result;
}

std::int64_t Dataset::action_count() const { return impl_->scalar("SELECT count(*) FROM actions"); }

DatasetStats Dataset::stats() const {
  DatasetStats stats;
  {
    // One read transaction: the counts and the per-primitive numbers describe the same snapshot even
    // while another process is writing.
    Transaction transaction(impl_->db, Transaction::Kind::read);
    Statement counts(impl_->db,
                     "SELECT (SELECT count(*) FROM episodes), (SELECT count(*) FROM actions), "
                     "(SELECT count(*) FROM images)");
    if (counts.step("cannot count rows")) {
      stats.episodes = counts.int64(0);
      stats.actions = counts.int64(1);
      stats.images = counts.int64(2);
    }
    Statement per_primitive(impl_->db,
                            "SELECT primitive, count(*), sum(refused_collision), avg(reward) FROM actions "
                            "GROUP BY primitive");
    while (per_primitive.step("cannot compute per-primitive statistics")) {
      const int index = per_primitive.integer(0);
      if (index < 0 || index >= primitive_count) continue;  // the CHECK constraint rules this out
      PrimitiveStats& p = stats.per_primitive[static_cast<std::size_t>(index)];
      p.attempts = per_primitive.int64(1);
      p.refused = per_primitive.int64(2);
      p.mean_reward = per_primitive.real(3);
    }
    transaction.commit();
  }
  // SQLite's own name of the file is absolute, so this does not depend on the working directory.
  const char* file = sqlite3_db_filename(impl_->db.get(), "main");
  const std::string main_file = file != nullptr && *file != '\0' ? file : impl_->db.path();
  stats.database_file_bytes = file_size_or_zero(main_file);
  stats.wal_file_bytes = file_size_or_zero(main_file + "-wal");
  return stats;
}

std::string Dataset::integrity_check() const {
  std::vector<std::string> problems;
  {
    Statement check(impl_->db, "PRAGMA integrity_check");
    while (check.step("cannot run integrity_check")) {
      std::string line = check.text(0);
      if (line != "ok") problems.push_back(std::move(line));
    }
  }
  Statement foreign(impl_->db, "PRAGMA foreign_key_check");
  while (foreign.step("cannot run foreign_key_check")) {
    problems.push_back("foreign key: " + foreign.text(0) + " row " + std::to_string(foreign.int64(1)) +
                       " refers to a missing row of " + foreign.text(2));
  }
  if (problems.empty()) return "ok";
  std::string text = problems.front();
  for (std::size_t k = 1; k < problems.size(); ++k) text.append("\n").append(problems[k]);
  return text;
}

}  // namespace pickahead

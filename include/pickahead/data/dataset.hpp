#pragma once
// The dataset of self-supervised manipulation data: episodes, depth images, the actions taken between
// them and the models trained on them (schema in docs/dataset.md), in one of two engines behind the
// same API:
//   - SQLite, the embedded default: a file path (or sqlite:PATH);
//   - PostgreSQL, for many collectors on several machines: postgresql://... or postgres://... (libpq's
//     connection URI; what it leaves out comes from the PG* environment variables, as for psql).
// The engines stay behind a pimpl so that users of this header need neither's headers nor link flags.
//
// Crash safety: every write is one transaction, so a killed process loses at most the write in flight;
// record_action stores an action together with its new images, so the dataset never holds an action
// whose images are missing. Readers see only committed actions.
//
// A Dataset is one connection: use it from one thread at a time. Many processes may open the same
// dataset and write at once (each its own episodes): SQLite writers wait for each other (busy timeout),
// the PostgreSQL server runs them side by side.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"

namespace pickahead {

// The schema this build writes (meta.schema_version). Version 1 (no models table) is migrated when opened
// for writing and read as it is when opened read_only; any other version throws.
inline constexpr int dataset_schema_version = 2;

enum class DatasetEngine { sqlite, postgresql };

// Where a dataset lives, parsed from a --db value.
struct DatasetLocation {
  DatasetEngine engine = DatasetEngine::sqlite;
  std::string target;   // the file path, or the connection URI for libpq (with its password, if any)
  std::string display;  // how messages and metadata name it: the path, or the URI without a password

  // "PATH" or "sqlite:PATH" -> SQLite; "postgresql://..." or "postgres://..." -> PostgreSQL. Throws
  // std::invalid_argument for an empty value or an empty path.
  static DatasetLocation parse(const std::string& value);
};

// The value with any password taken out (user:password@ and password=... of a URI); paths unchanged.
// For everything that is printed or stored, e.g. a model's metadata.
std::string redact_dataset_location(const std::string& value);

enum class OpenMode {
  create_or_open,  // create the file and schema if missing, else open it for reading and writing
  read_only,       // the file must exist; every write throws
};

struct EpisodeInfo {
  std::string object_set{};  // name of the object set in the bins, e.g. "blocks"
  int object_count = 0;      // objects in the scene at the start
  std::uint64_t seed = 0;    // seed of the scene and policy
  std::string policy{};      // policy collecting the episode, e.g. "random"
};

struct Episode {
  std::int64_t id = 0;
  EpisodeInfo info{};
  std::string started_at{};  // ISO 8601 UTC, set by the dataset at begin_episode
};

// One row of the actions table: what was done, what came of it, and the images around it.
// Default member initializers everywhere, so that designated initializers may leave members out
// without GCC's -Wmissing-field-initializers.
struct ActionRecord {
  std::int64_t id = 0;          // assigned by record_action; ignored on input
  std::int64_t episode_id = 0;  // from begin_episode
  int step = 0;                 // index of the action in its episode, from 0; unique per episode
  Action action{};              // pose (m, rad), primitive, bin
  Outcome outcome{};            // reward, opening, refusal, ... (outcome.robot_time_s: this action's cost)
  std::optional<double> estimated_reward{};  // the policy's prediction, if it made one
  std::optional<double> estimated_sigma{};   // its uncertainty (standard deviation, >= 0), if any
  double cumulative_robot_time_s = 0.0;      // episode's robot time at the end of this action
  std::string policy{};                      // policy that chose the action: "random", "epsilon_greedy", ...
  std::optional<double> epsilon{};           // exploration rate (0..1) of an epsilon-greedy policy
  // Input of record_action(record); the three-argument record_action ignores them and returns the ids.
  std::int64_t image_before_id = 0;
  std::int64_t image_after_id = 0;
  std::string created_at{};  // ISO 8601 UTC, set by the dataset; ignored on input
};

// One side of record_action: an image already in the dataset (its id), or a new image that
// record_action stores in the same transaction as the action. Holds a reference: the image must outlive
// the call. The constructors are implicit so that callers pass an id or an image directly.
class ImageInput {
 public:
  ImageInput(std::int64_t stored_id) : stored_id_(stored_id) {}
  ImageInput(const OrthographicImage& image) : image_(&image) {}
  bool is_stored() const { return image_ == nullptr; }
  std::int64_t stored_id() const { return stored_id_; }
  const OrthographicImage& image() const { return *image_; }

 private:
  std::int64_t stored_id_ = 0;
  const OrthographicImage* image_ = nullptr;
};

// Ids that record_action assigned or reused; pass image_after_id as the next action's before image.
struct RecordedIds {
  std::int64_t action_id = 0;
  std::int64_t image_before_id = 0;
  std::int64_t image_after_id = 0;
};

// E.g. dataset.actions({.primitive = Primitive::shift_x}).
struct ActionFilter {
  std::optional<std::int64_t> episode_id = std::nullopt;
  std::optional<Primitive> primitive = std::nullopt;
  std::optional<std::int64_t> min_id = std::nullopt;  // only actions with id >= this (e.g. the new ones)
};

struct PrimitiveStats {
  std::int64_t attempts = 0;  // action rows with this primitive, refused ones included
  std::int64_t refused = 0;   // of those, refused for a wall collision
  double mean_reward = 0.0;   // over all attempts; 0 when there are none
};

// A model published into the dataset (e.g. by a trainer, for collectors on other machines to act with).
struct PublishedModel {
  std::int64_t id = 0;                 // increasing: a larger id is a newer model
  std::string name{};                  // which model, e.g. "manipulation"
  std::int64_t trained_on_actions = 0; // actions in the dataset its training saw
  nlohmann::json metadata = nlohmann::json::object();
  std::string created_at{};            // ISO 8601 UTC
};

struct DatasetStats {
  std::int64_t episodes = 0;
  std::int64_t actions = 0;
  std::int64_t images = 0;
  std::array<PrimitiveStats, primitive_count> per_primitive{};  // indexed by index_of(Primitive)
  std::uint64_t database_file_bytes = 0;  // the main file (PostgreSQL: the dataset's tables and indexes)
  std::uint64_t wal_file_bytes = 0;       // the write-ahead log (<path>-wal), 0 when absent or PostgreSQL
  std::uint64_t size_on_disk_bytes() const { return database_file_bytes + wal_file_bytes; }
};

class Dataset {
 public:
  // `location`: a --db value (DatasetLocation::parse). Throws std::runtime_error naming the location
  // (without password) and the problem: missing file (read_only), not a SQLite database, no connection
  // to the server, not a pickahead dataset (tables missing), or another schema_version.
  static Dataset open(const std::string& location, OpenMode mode);

  Dataset(Dataset&&) noexcept;
  Dataset& operator=(Dataset&&) noexcept;
  Dataset(const Dataset&) = delete;
  Dataset& operator=(const Dataset&) = delete;
  ~Dataset();

  const std::string& path() const;  // the file, or the URI without password
  DatasetEngine engine() const;
  bool read_only() const;

  // meta table. The collection config is free-form JSON describing how the data was collected.
  void set_collection_config(const nlohmann::json& config);
  nlohmann::json collection_config() const;
  std::optional<std::string> meta_value(const std::string& key) const;

  std::int64_t begin_episode(const EpisodeInfo& info);
  std::vector<Episode> episodes() const;

  // Stores the 16-bit encoding of the image (OrthographicImage::to_u16) losslessly as a PNG, with its
  // geometry. Throws std::invalid_argument for an empty image.
  std::int64_t store_image(const OrthographicImage& image);
  // The stored image: to_u16() of the result equals to_u16() of the image that was stored. Throws
  // std::runtime_error naming the image id when it does not exist or its data does not decode.
  OrthographicImage load_image(std::int64_t id) const;

  // Inserts the images given as OrthographicImage and the action row in one transaction; images given
  // by id must exist already. record.id, image ids and created_at are ignored. Throws
  // std::invalid_argument for non-finite numbers or a negative step, std::runtime_error when the
  // episode or an image id does not exist or the step is already taken; nothing is written then.
  RecordedIds record_action(const ActionRecord& record, const ImageInput& before, const ImageInput& after);
  // The same with both images already stored: uses record.image_before_id and record.image_after_id.
  std::int64_t record_action(const ActionRecord& record);

  // Actions in id order (the order they were recorded), optionally only one episode or primitive.
  std::vector<ActionRecord> actions(const ActionFilter& filter = {}) const;
  std::int64_t action_count() const;
  DatasetStats stats() const;

  // Publishes a model's bytes (e.g. a torch::save checkpoint) under `name`; returns its id. Committed
  // at once, so that other processes see it with their next latest_model.
  std::int64_t publish_model(const std::string& name, std::int64_t trained_on_actions, const nlohmann::json& metadata,
                             std::span<const std::uint8_t> bytes);
  // The newest model published under `name` (without its bytes), if any.
  std::optional<PublishedModel> latest_model(const std::string& name) const;
  std::vector<PublishedModel> published_models() const;  // all of them, oldest first, without bytes
  // Throws std::runtime_error naming the id when there is no such model.
  std::vector<std::uint8_t> model_bytes(std::int64_t id) const;

  // "ok", or the problems found, one per line: actions whose episode or images are missing, and what
  // the engine's own checks report (SQLite's integrity_check and foreign_key_check).
  std::string integrity_check() const;

 private:
  struct Impl;
  explicit Dataset(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pickahead

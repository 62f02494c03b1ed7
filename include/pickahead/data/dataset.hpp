#pragma once
// The dataset of self-supervised manipulation data: one SQLite file holding episodes, depth images and
// the actions taken between them (schema in docs/dataset.md). SQLite stays behind a pimpl so that users
// of this header need neither sqlite3.h nor the library's link flags.
//
// Crash safety: the file is in WAL mode and every write is one transaction, so a killed process loses at
// most the write in flight; record_action stores an action together with its new images, so the file
// never holds an action whose images are missing.
//
// A Dataset is one SQLite connection: use it from one thread at a time. Several processes may open the
// same file; writers wait for each other (busy timeout) and readers do not block writers.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"

namespace pickahead {

// The schema this build reads and writes (meta.schema_version). Opening any other version throws.
inline constexpr int dataset_schema_version = 1;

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
};

struct PrimitiveStats {
  std::int64_t attempts = 0;  // action rows with this primitive, refused ones included
  std::int64_t refused = 0;   // of those, refused for a wall collision
  double mean_reward = 0.0;   // over all attempts; 0 when there are none
};

struct DatasetStats {
  std::int64_t episodes = 0;
  std::int64_t actions = 0;
  std::int64_t images = 0;
  std::array<PrimitiveStats, primitive_count> per_primitive{};  // indexed by index_of(Primitive)
  std::uint64_t database_file_bytes = 0;  // the main file
  std::uint64_t wal_file_bytes = 0;       // the write-ahead log (<path>-wal), 0 when absent
  std::uint64_t size_on_disk_bytes() const { return database_file_bytes + wal_file_bytes; }
};

class Dataset {
 public:
  // Throws std::runtime_error naming the path and the problem: missing file (read_only), not a SQLite
  // database, not a pickahead dataset (tables missing), or another schema_version.
  static Dataset open(const std::string& path, OpenMode mode);

  Dataset(Dataset&&) noexcept;
  Dataset& operator=(Dataset&&) noexcept;
  Dataset(const Dataset&) = delete;
  Dataset& operator=(const Dataset&) = delete;
  ~Dataset();

  const std::string& path() const;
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

  // "ok", or the problems SQLite's integrity_check and foreign_key_check report, one per line.
  std::string integrity_check() const;

 private:
  struct Impl;
  explicit Dataset(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pickahead

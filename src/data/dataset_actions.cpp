// The episodes and actions tables: an episode per scene, an action per row with its before and after
// images, and the queries over them.
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "dataset_impl.hpp"

namespace pickahead {

namespace {

using sql::Parameter;
using sql::Rows;
using sql::Transaction;
using dataset_storage::EncodedImage;
using dataset_storage::encode_image;

// The action columns in the order read_action expects them.
constexpr const char* action_columns =
    "id, episode_id, step, bin, x, y, z, a, primitive, reward, estimated_reward, estimated_sigma, "
    "final_opening_m, refused_collision, objects_moved, objects_lost, physics_reset, action_time_s, robot_time_s, "
    "policy, epsilon, image_before_id, image_after_id, created_at";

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

ActionRecord read_action(const Rows& rows, std::size_t r) {
  ActionRecord a;
  a.id = rows.int64(r, 0);
  a.episode_id = rows.int64(r, 1);
  a.step = rows.integer(r, 2);
  a.action.bin = rows.integer(r, 3);
  a.action.pose = {rows.real(r, 4), rows.real(r, 5), rows.real(r, 6), rows.real(r, 7)};
  a.action.primitive = primitive_from_index(rows.integer(r, 8));
  a.outcome.reward = rows.real(r, 9);
  a.estimated_reward = rows.optional_real(r, 10);
  a.estimated_sigma = rows.optional_real(r, 11);
  a.outcome.final_opening_m = rows.real(r, 12);
  a.outcome.refused_collision = rows.integer(r, 13) != 0;
  a.outcome.objects_moved_to_other_bin = rows.integer(r, 14);
  a.outcome.objects_lost = rows.integer(r, 15);
  a.outcome.physics_reset = rows.integer(r, 16) != 0;
  a.outcome.robot_time_s = rows.real(r, 17);
  a.cumulative_robot_time_s = rows.real(r, 18);
  a.policy = rows.text(r, 19);
  a.epsilon = rows.optional_real(r, 20);
  a.image_before_id = rows.int64(r, 21);
  a.image_after_id = rows.int64(r, 22);
  a.created_at = rows.text(r, 23);
  return a;
}

}  // namespace

std::int64_t Dataset::Impl::insert_action(const ActionRecord& r, std::int64_t before_id, std::int64_t after_id) {
  const Rows rows = db->query(
      "INSERT INTO actions (episode_id, step, bin, x, y, z, a, primitive, reward, estimated_reward, "
      "estimated_sigma, final_opening_m, refused_collision, objects_moved, objects_lost, physics_reset, "
      "action_time_s, robot_time_s, policy, epsilon, image_before_id, image_after_id) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22) "
      "RETURNING id",
      {r.episode_id, std::int64_t{r.step}, std::int64_t{r.action.bin}, r.action.pose.x, r.action.pose.y,
       r.action.pose.z, r.action.pose.a, std::int64_t{index_of(r.action.primitive)}, r.outcome.reward,
       sql::optional_parameter(r.estimated_reward), sql::optional_parameter(r.estimated_sigma),
       r.outcome.final_opening_m, std::int64_t{r.outcome.refused_collision ? 1 : 0},
       std::int64_t{r.outcome.objects_moved_to_other_bin}, std::int64_t{r.outcome.objects_lost},
       std::int64_t{r.outcome.physics_reset ? 1 : 0}, r.outcome.robot_time_s, r.cumulative_robot_time_s,
       std::string_view(r.policy), sql::optional_parameter(r.epsilon), before_id, after_id},
      "cannot insert action (episode " + std::to_string(r.episode_id) + ", step " + std::to_string(r.step) + ")");
  return rows.int64(0, 0);
}

std::int64_t Dataset::begin_episode(const EpisodeInfo& info) {
  impl_->require_writable("begin an episode");
  if (info.object_count < 0) {
    throw std::invalid_argument("episode: object_count must be >= 0, got " + std::to_string(info.object_count));
  }
  Transaction transaction(*impl_->db, true);
  // The databases' integers are signed 64 bit; the seed keeps its bits (modular conversion, exact both ways).
  const Rows rows = impl_->db->query(
      "INSERT INTO episodes (object_set, object_count, seed, policy) VALUES (?1, ?2, ?3, ?4) RETURNING id",
      {std::string_view(info.object_set), std::int64_t{info.object_count}, static_cast<std::int64_t>(info.seed),
       std::string_view(info.policy)},
      "cannot insert episode");
  transaction.commit();
  return rows.int64(0, 0);
}

std::vector<Episode> Dataset::episodes() const {
  const Rows rows = impl_->db->query(
      "SELECT id, object_set, object_count, seed, policy, started_at FROM episodes ORDER BY id", {},
      "cannot read episodes");
  std::vector<Episode> result;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    Episode episode;
    episode.id = rows.int64(r, 0);
    episode.info.object_set = rows.text(r, 1);
    episode.info.object_count = rows.integer(r, 2);
    episode.info.seed = static_cast<std::uint64_t>(rows.int64(r, 3));
    episode.info.policy = rows.text(r, 4);
    episode.started_at = rows.text(r, 5);
    result.push_back(std::move(episode));
  }
  return result;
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

  Transaction transaction(*impl_->db, true);
  if (!impl_->has_row("SELECT 1 FROM episodes WHERE id = ?1", record.episode_id)) {
    impl_->db->fail("cannot record action: episode " + std::to_string(record.episode_id) + " does not exist");
  }
  for (const ImageInput* input : {&before, &after}) {
    if (input->is_stored() && !impl_->has_row("SELECT 1 FROM images WHERE id = ?1", input->stored_id())) {
      impl_->db->fail("cannot record action: image " + std::to_string(input->stored_id()) + " does not exist");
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
  // Only the conditions in use, so that the database can pick the matching index; parameters numbered
  // from 1 without gaps, as PostgreSQL needs.
  std::string sql = std::string("SELECT ") + action_columns + " FROM actions";
  std::vector<Parameter> parameters;
  const auto add_condition = [&](const char* condition, std::int64_t value) {
    parameters.emplace_back(value);
    sql += std::string(parameters.size() == 1 ? " WHERE " : " AND ") + condition + " ?" +
           std::to_string(parameters.size());
  };
  if (filter.episode_id) add_condition("episode_id =", *filter.episode_id);
  if (filter.primitive) add_condition("primitive =", index_of(*filter.primitive));
  if (filter.min_id) add_condition("id >=", *filter.min_id);
  sql += " ORDER BY id";
  const Rows rows = impl_->db->query(sql, parameters, "cannot read actions");
  std::vector<ActionRecord> result;
  result.reserve(rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r) result.push_back(read_action(rows, r));
  return result;
}

std::int64_t Dataset::action_count() const { return impl_->scalar("SELECT count(*) FROM actions"); }

}  // namespace pickahead

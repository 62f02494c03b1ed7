// CollectConfig's fields, described once: reading, the dataset's record and `pickahead collect`'s options.

#include <cstdint>
#include <limits>

#include "pickahead/learning/collector.hpp"

namespace pickahead {

namespace {
constexpr int max_actions = 10'000'000;
constexpr int max_objects = 500;
constexpr int max_worker = 100'000;
}  // namespace

const ConfigSchema<CollectScene>& CollectScene::schema() {
  using S = CollectScene;
  static const auto schema = ConfigSchema<S>()
                                 .field("object_set", &S::object_set, "object set of the scene (blocks, mixed, novel)")
                                 .field("object_count", &S::object_count, 1, max_objects, "objects dropped into bin 0");
  return schema;
}

ManipulationTrainingConfig CollectConfig::default_retraining() {
  ManipulationTrainingConfig training;
  training.max_epochs = 8;
  return training;
}

const ConfigSchema<CollectConfig>& CollectConfig::schema() {
  using C = CollectConfig;
  static const auto schema =
      ConfigSchema<C>()
          .field("db_path", &C::db_path,
                 "dataset, created or resumed: a SQLite file (PATH or sqlite:PATH) or postgresql://USER@HOST:PORT/DB")
          .field("model_path", &C::model_path, "checkpoint of M (default: DB.model.pt for a SQLite file)")
          .field("object_set", &C::object_set, "object set of the primary scene (blocks, mixed, novel)")
          .field("object_count", &C::object_count, 0, max_objects, "objects dropped into bin 0 in the primary scene")
          .list("alternate_scenes", &C::alternate_scenes, CollectScene::schema(),
                "scenes that alternate with the primary one, episode by episode (e.g. blocks beside mixed)")
          .field("actions", &C::actions, 1, max_actions, "actions in the dataset when done")
          .field("random_actions", &C::random_actions, 0, max_actions, "random actions first (at 30000 actions; scaled)")
          .field("epsilon_zero_at", &C::epsilon_zero_at, 0, max_actions,
                 "epsilon reaches 0 here (at 30000 actions; scaled)")
          .field("retrain_every", &C::retrain_every, 1, max_actions, "actions between retrainings")
          .field("background_training", &C::background_training,
                 "retrain beside the collection, one interval behind (false: between actions, the robot waits)")
          .field("episode_actions", &C::episode_actions, 1, max_actions, "actions per scene")
          .field("episode_failure_limit", &C::episode_failure_limit, 0, max_actions,
                 "a fresh scene after this many failed grasps in a row (0: never)")
          .field("random_shift_probability", &C::random_shift_probability, 0.0, 1.0,
                 "share of shifts among the random actions")
          .field("primitive_epsilon", &C::primitive_epsilon, 0.0, 1.0,
                 "share of non-random actions that are the best action of a uniformly drawn primitive (4 openings, "
                 "2 shifts)")
          .field("shift_reward_radius_m", &C::shift_reward_radius_m, 0.001, 1.0,
                 "a shift's reward: the change of the best grasp reward within a square of twice this side")
          .field("shift_reward_noise_margin", &C::shift_reward_noise_margin, 0.0, 1.0,
                 "... less this margin, above what sensor noise alone changes it (docs/simulation.md)")
          .list("also_train_on", &C::also_train_on,
                "datasets whose windows every retraining uses beside the collection's own (e.g. earlier collections)")
          .field("seed", &C::seed, 0, std::numeric_limits<std::uint64_t>::max(), "seed of the scenes and the actions")
          .optional("worker", &C::worker, 0, max_worker,
                    "run as collector K of several on one dataset: own scenes, no retraining, acting with the newest M "
                    "that `train manipulation --follow` publishes into the dataset")
          .object("model", &C::model, ManipulationModelConfig::schema(), "the architecture of M")
          .object("training", &C::training, ManipulationTrainingConfig::schema(), "each retraining of M")
          .object("policy", &C::policy, LearnedPolicyConfig::schema(), "the greedy part of epsilon-greedy");
  return schema;
}

nlohmann::json CollectConfig::alternate_scenes_json() const { return schema().to_json(*this).at("alternate_scenes"); }

nlohmann::json CollectConfig::to_json(const nlohmann::json& robot) const {
  nlohmann::json record = schema().to_json(*this);
  for (const char* left_out : {"db_path", "model_path", "worker", "policy"}) record.erase(left_out);
  record["random_actions"] = scaled_random_actions();
  record["epsilon_zero_at"] = scaled_epsilon_zero_at();
  record["objective"] = to_string(policy.objective);
  record["robot"] = robot;
  return record;
}

}  // namespace pickahead

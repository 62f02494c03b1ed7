// Several collectors and a trainer on one dataset: follow_and_retrain on a SQLite file, and real
// `pickahead collect --worker K` and `train manipulation --follow` processes on the throwaway PostgreSQL
// server of CTest's fixture `postgres`, with the trainer killed (SIGKILL) half way and restarted.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "child_processes.hpp"
#include "learning_test_util.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/learning/collector.hpp"
#include "pickahead/learning/follow_training.hpp"
#include "pickahead/learning/published_models.hpp"
#include "pickahead/sim/robot_factory.hpp"
#include "postgres_test_server.hpp"

namespace pickahead {
namespace {

using test::start_shell;
using test::wait_for_exit;

std::string last_line(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

TEST(FollowTraining, RetrainsOnWhatHasArrivedPublishesAndResumesFromTheNewestModel) {
  const auto dir = fresh_test_dir("follow_sqlite");
  CollectConfig collection;
  collection.db_path = (dir / "data.db").string();
  collection.model_path = (dir / "collector.pt").string();
  collection.object_set = "blocks";
  collection.object_count = 6;
  collection.actions = 20;
  collection.retrain_every = 1000;  // the collector itself does not retrain in between
  collection.episode_actions = 10;
  collection.seed = 3;
  collection.model = ManipulationModelConfig::tiny();
  collection.training.max_epochs = 1;
  collection.policy.maps.rotations = 4;
  sim::SimConfig scenes;
  scenes.scene.object_set = "blocks";
  scenes.scene.object_count = 6;
  scenes.camera.sensor_model = false;
  collect(sim::sim_robot_factory(scenes), collection);

  FollowTrainingConfig config;
  config.db = collection.db_path;
  config.retrain_every = 8;
  config.until_actions = 0;  // the collection's target: 20
  config.poll_interval_s = 0.05;
  config.model = ManipulationModelConfig::tiny();
  config.training.max_epochs = 1;
  config.model_out = (dir / "shared" / "m.pt").string();
  std::filesystem::create_directories(dir / "shared");
  std::vector<std::int64_t> trained_on;
  const FollowSummary first = follow_and_retrain(config, [&](const FollowEvent& e) { trained_on.push_back(e.trained_on_actions); });
  // All 20 actions are there at once: one retraining on everything (the boundaries passed are one due).
  EXPECT_EQ(first.retrainings, 1);
  EXPECT_EQ(trained_on, (std::vector<std::int64_t>{20}));
  const Dataset dataset = Dataset::open(collection.db_path, OpenMode::read_only);
  const std::optional<PublishedModel> latest = dataset.latest_model(published_manipulation_model_name);
  ASSERT_TRUE(latest);
  EXPECT_EQ(latest->trained_on_actions, 20);
  EXPECT_EQ(latest->id, first.published_id);
  const ManipulationModelHandle published = load_published_manipulation_model(dataset, *latest);
  const ManipulationModelHandle shared = ManipulationModelHandle::load(config.model_out);
  EXPECT_EQ(published.metadata().extra["actions_at_training"], 20);
  EXPECT_EQ(shared.metadata().extra["actions_at_training"], 20);
  EXPECT_EQ(published.metadata().dataset_id, collection.db_path);
  // Restarted (as after a kill): the newest published M has seen the target, so there is nothing to do.
  const FollowSummary again = follow_and_retrain(config);
  EXPECT_EQ(again.retrainings, 0);
  EXPECT_EQ(again.published_id, first.published_id);
  FollowTrainingConfig bad = config;
  bad.retrain_every = 0;
  EXPECT_THROW(follow_and_retrain(bad), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

TEST(FollowTraining, TwoWorkersAndATrainerKilledHalfWayOnOnePostgresDataset) {
  PICKAHEAD_TEST_DATABASE_OR_SKIP(db);
  const auto dir = fresh_test_dir("follow_postgres");
  std::ofstream(dir / "tiny.json") << ManipulationModelConfig::tiny().to_json().dump();
  const std::string executable = PICKAHEAD_EXECUTABLE;
  const std::string model = " --model-config " + (dir / "tiny.json").string();
  constexpr int target = 32;
  const std::string trainer = executable + " train manipulation --db " + db +
                              " --follow --retrain-every 8 --epochs 2 --poll-interval 0.1 --json" + model;
  const auto worker = [&](int k) {
    return executable + " collect --objects blocks --count 6 --actions " + std::to_string(target) +
           " --episode-actions 12 --rotations 4 --seed 5 --no-sensor-model --json --worker " + std::to_string(k) +
           model + " --db " + db + " > " + (dir / ("worker" + std::to_string(k) + ".out")).string() + " 2> " +
           (dir / ("worker" + std::to_string(k) + ".err")).string();
  };
  const auto action_count = [&]() -> std::int64_t {
    try {
      return Dataset::open(db, OpenMode::read_only).action_count();
    } catch (const std::exception&) {
      return 0;  // the schema may not be there yet
    }
  };
  const auto latest_published = [&]() -> std::int64_t {
    const auto latest = Dataset::open(db, OpenMode::read_only).latest_model(published_manipulation_model_name);
    return latest ? latest->id : 0;
  };
  // The first worker creates the dataset (with its collection config, whose target the trainer follows).
  const pid_t worker0 = start_shell(worker(0));
  const pid_t worker1 = start_shell(worker(1));
  // The workers are paused once a retraining is due (8 actions), and go on only after the trainer has
  // published: so the first M is trained half way, and the workers have actions left to pick it up in,
  // whichever side is faster.
  const bool first_boundary = test::wait_until([&] { return action_count() >= 8; });
  ASSERT_EQ(kill(worker0, SIGSTOP), 0);
  ASSERT_EQ(kill(worker1, SIGSTOP), 0);
  const auto resume_workers = [&] {
    kill(worker0, SIGCONT);
    kill(worker1, SIGCONT);
  };
  if (!first_boundary) resume_workers();
  ASSERT_TRUE(first_boundary) << "the workers recorded fewer than 8 actions within " << test::hang_guard_s << " s: "
                              << last_line(dir / "worker0.err");
  const std::int64_t paused_at = action_count();
  EXPECT_LT(paused_at, target - 2) << "the workers were paused too late to pick up a model";
  pid_t trainer_process = start_shell(trainer + " > /dev/null 2> " + (dir / "trainer-killed.err").string());

  // Kill the trainer once it has published a model, well before the end (the workers wait).
  std::int64_t published = 0;
  test::wait_until([&] { return (published = latest_published()) > 0; });
  ASSERT_EQ(kill(trainer_process, SIGKILL), 0);
  EXPECT_EQ(wait_for_exit(trainer_process), 128 + SIGKILL);
  resume_workers();
  ASSERT_GT(published, 0) << "the trainer published nothing: " << last_line(dir / "trainer-killed.err");
  EXPECT_LE(Dataset::open(db, OpenMode::read_only).latest_model(published_manipulation_model_name)->trained_on_actions,
            paused_at);
  trainer_process = start_shell(trainer + " > " + (dir / "trainer.out").string() + " 2> " + (dir / "trainer.err").string());

  EXPECT_EQ(wait_for_exit(worker0), 0) << last_line(dir / "worker0.err");
  EXPECT_EQ(wait_for_exit(worker1), 0) << last_line(dir / "worker1.err");
  ASSERT_EQ(wait_for_exit(trainer_process), 0) << last_line(dir / "trainer.err");

  const Dataset dataset = Dataset::open(db, OpenMode::read_only);
  EXPECT_EQ(dataset.integrity_check(), "ok");
  // Each worker's action in flight may land after the target.
  EXPECT_GE(dataset.action_count(), target);
  EXPECT_LE(dataset.action_count(), target + 1);
  // Scenes of their own: the two workers' episode seeds are disjoint, and both collected.
  CollectConfig seeds;
  seeds.seed = 5;
  std::set<int> workers_seen;
  for (const Episode& e : dataset.episodes()) {
    for (int k = 0; k < 2; ++k) {
      seeds.worker = k;
      if (e.info.seed >= seeds.episode_seed(0) && e.info.seed < seeds.episode_seed(1000)) workers_seen.insert(k);
    }
    int expected = 0;
    for (const ActionRecord& a : dataset.actions({.episode_id = e.id})) EXPECT_EQ(a.step, expected++);
  }
  EXPECT_EQ(workers_seen, (std::set<int>{0, 1}));
  // The models: newer ones saw more actions, the last one all of the target; the restarted trainer went on
  // from the newest published one.
  const std::vector<PublishedModel> models = dataset.published_models();
  ASSERT_GE(models.size(), 2u);
  for (std::size_t k = 1; k < models.size(); ++k) {
    EXPECT_GT(models[k].id, models[k - 1].id);
    EXPECT_GE(models[k].trained_on_actions, models[k - 1].trained_on_actions);
  }
  EXPECT_GE(models.back().trained_on_actions, target);
  EXPECT_EQ(models.back().metadata["config"], ManipulationModelConfig::tiny().to_json());
  const nlohmann::json trainer_summary = nlohmann::json::parse(last_line(dir / "trainer.out"));
  EXPECT_EQ(trainer_summary["published_id"], models.back().id);
  // The workers acted with published models (picked up between actions).
  int picked_up = 0;
  for (int k = 0; k < 2; ++k) {
    picked_up += nlohmann::json::parse(last_line(dir / ("worker" + std::to_string(k) + ".out")))["retrainings"].get<int>();
  }
  EXPECT_GE(picked_up, 1);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead

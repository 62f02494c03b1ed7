// Learning: training on a fixed small set, a tiny collection, and resume after SIGKILL (a real
// subprocess of the pickahead executable).
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "child_processes.hpp"
#include "learning_test_util.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/learning/collector.hpp"
#include "pickahead/learning/manipulation_training.hpp"
#include "pickahead/learning/training_set.hpp"
#include "pickahead/sim/robot_factory.hpp"

namespace pickahead {
namespace {

std::filesystem::path fresh_dir(const std::string& name) { return fresh_test_dir(name); }

TEST(TrainManipulation, ValidationLossFallsAndTheBestEpochIsKept) {
  const TrainingSet data = synthetic_set(128, 1);
  ManipulationModelConfig tiny = ManipulationModelConfig::tiny();
  tiny.dropout = 0.1;               // 4-8 channels do not survive the default 0.4
  tiny.batch_norm_momentum = 0.1;   // running statistics must follow within ~100 steps
  ManipulationModelHandle model = ManipulationModelHandle::create(tiny, 3);
  ManipulationTrainingConfig config;
  config.max_epochs = 25;
  config.patience = 25;
  config.learning_rate = 3e-3;
  config.seed = 5;
  const TrainingReport report = train_manipulation(model, data, config);
  ASSERT_FALSE(report.epochs.empty());
  EXPECT_EQ(report.train_samples + report.validation_samples, data.size());
  EXPECT_GT(report.validation_samples, 0u);
  EXPECT_LT(report.best_validation_loss, 0.8 * report.epochs.front().validation_loss);
  EXPECT_GT(report.best_validation_accuracy, 0.9);
  // The model holds the best epoch's weights: in eval mode it ranks windows with an object above empty
  // ones (absolute values lag behind: BatchNorm's running statistics move slowly, momentum 0.01).
  const auto prediction = model.predict_windows(data.windows);
  for (int i = 0; i + 1 < 16; i += 2) {
    EXPECT_GT(prediction.reward(i, Primitive::grasp_050), prediction.reward(i + 1, Primitive::grasp_050)) << i;
  }
}

// With the whole loss on the teacher (distillation weight 1) the student never sees a label, yet it learns
// what the teacher learned, on every channel.
TEST(TrainManipulation, DistillationLearnsTheTeachersOutputsWithoutLabels) {
  const TrainingSet data = synthetic_set(128, 1);
  ManipulationModelConfig tiny = ManipulationModelConfig::tiny();
  tiny.dropout = 0.1;
  tiny.batch_norm_momentum = 0.1;
  ManipulationTrainingConfig config;
  config.max_epochs = 25;
  config.patience = 25;
  config.learning_rate = 3e-3;
  config.seed = 5;
  ManipulationModelHandle teacher = ManipulationModelHandle::create(tiny, 3);
  train_manipulation(teacher, data, config);

  ManipulationModelConfig narrower = tiny;
  narrower.conv_channels[0] += 2;  // another architecture than the teacher's
  ManipulationModelHandle student = ManipulationModelHandle::create(narrower, 8);
  TrainingSet unlabelled = data;
  for (float& r : unlabelled.reward) r = 0.5f;  // labels that carry nothing
  for (auto& t : unlabelled.type) t = -1;
  config.distillation_weight = 1.0;
  config.max_epochs = 12;
  config.patience = 12;
  config.batch_size = 8;  // more steps per epoch
  const ManipulationModelHandle untrained = student.clone();
  train_manipulation(student, unlabelled, config, {}, teacher);

  const auto taught = teacher.predict_windows(data.windows);
  const auto learned = student.predict_windows(data.windows);
  const auto before = untrained.predict_windows(data.windows);
  const auto mean_difference = [&](const WindowPrediction& p) {
    double sum = 0.0;
    for (std::size_t k = 0; k < p.rewards.size(); ++k) sum += std::abs(p.rewards[k] - taught.rewards[k]);
    return sum / static_cast<double>(p.rewards.size());
  };
  EXPECT_LT(mean_difference(learned), 0.5 * mean_difference(before))
      << mean_difference(learned) << " vs " << mean_difference(before) << " before";
  int ranked = 0;
  for (int i = 0; i + 1 < 32; i += 2) {
    ranked += learned.reward(i, Primitive::grasp_050) > learned.reward(i + 1, Primitive::grasp_050) ? 1 : 0;
  }
  EXPECT_GE(ranked, 15) << "windows with an object above empty ones, of 16 pairs";

  ManipulationModelConfig other_window = tiny;
  other_window.window_side_m = 0.12;
  EXPECT_THROW(train_manipulation(ManipulationModelHandle::create(other_window, 1), data, config, {}, teacher),
               std::invalid_argument);
}

TEST(TrainManipulation, RefusesAnEmptySet) {
  ManipulationModelHandle model = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3);
  EXPECT_THROW(train_manipulation(model, TrainingSet{}, {}), std::invalid_argument);
}

TEST(CollectConfig, ScheduleScalesDownAndFallsLinearly) {
  CollectConfig c;
  c.actions = 30000;
  EXPECT_EQ(c.scaled_random_actions(), 4000);
  EXPECT_DOUBLE_EQ(c.epsilon_at(3999), 1.0);
  EXPECT_NEAR(c.epsilon_at(17000), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(c.epsilon_at(30000), 0.0);
  c.actions = 3000;
  EXPECT_EQ(c.scaled_random_actions(), 400);
  EXPECT_EQ(c.scaled_epsilon_zero_at(), 3000);
}

CollectConfig tiny_collection(const std::filesystem::path& dir, int actions) {
  CollectConfig c;
  c.db_path = (dir / "data.db").string();
  c.object_set = "blocks";
  c.object_count = 6;
  c.actions = actions;
  c.retrain_every = 8;
  c.episode_actions = 12;
  c.seed = 11;
  c.model = ManipulationModelConfig::tiny();
  c.training.max_epochs = 2;
  c.policy.maps.rotations = 4;
  return c;
}

// The scenes of tiny_collection: 6 blocks, no sensor model.
RobotFactory tiny_scenes() {
  sim::SimConfig scenes;
  scenes.scene.object_set = "blocks";
  scenes.scene.object_count = 6;
  scenes.camera.sensor_model = false;
  return sim::sim_robot_factory(scenes);
}

TEST(Collect, TinyCollectionLeavesAConsistentDatasetAndCheckpoint) {
  const auto dir = fresh_dir("tiny");
  const CollectConfig config = tiny_collection(dir, 20);
  int progress_calls = 0;
  const CollectSummary summary = collect(tiny_scenes(), config, [&](const CollectProgress& p) {
    ++progress_calls;
    EXPECT_LE(p.actions, p.target);
  });
  EXPECT_EQ(summary.actions_after, 20);
  EXPECT_EQ(progress_calls, 20);
  EXPECT_EQ(summary.retrainings, 3);  // at 8, 16 and the last action
  const CollectTiming& t = summary.timing;
  EXPECT_GT(t.robot_s, 0.0);
  EXPECT_GT(t.dataset_s, 0.0);
  EXPECT_GT(t.retraining_s, 0.0);  // the last retraining runs in the foreground
  EXPECT_LE(t.policy_s + t.robot_s + t.shift_reward_s + t.dataset_s + t.retraining_s, summary.wall_time_s);
  EXPECT_TRUE(summary.to_json()["time_s"].contains("robot"));
  const Dataset dataset = Dataset::open(config.db_path, OpenMode::read_only);
  EXPECT_EQ(dataset.action_count(), 20);
  EXPECT_EQ(dataset.integrity_check(), "ok");
  EXPECT_GE(dataset.episodes().size(), 2u);
  int greedy = 0;
  for (const ActionRecord& a : dataset.actions()) {
    EXPECT_FALSE(a.outcome.refused_collision);
    EXPECT_GE(a.outcome.reward, 0.0);
    EXPECT_LE(a.outcome.reward, 1.0);
    EXPECT_NO_THROW(dataset.load_image(a.image_before_id));
    // The greedy policy's estimate and its sigma_a (0 on a measured image); random actions have neither.
    if (a.policy == "greedy") {
      ++greedy;
      EXPECT_TRUE(a.estimated_reward.has_value());
      EXPECT_EQ(a.estimated_sigma, 0.0);
    } else {
      EXPECT_EQ(a.policy, "random");
      EXPECT_FALSE(a.estimated_reward.has_value());
      EXPECT_FALSE(a.estimated_sigma.has_value());
    }
  }
  EXPECT_GT(greedy, 0);
  const auto model = ManipulationModelHandle::load(config.db_path + ".model.pt");
  EXPECT_EQ(model.metadata().extra["actions_at_training"], 20);
  // Training windows of several datasets (here the same one twice): every window of each, and no
  // episode id shared between them, so the validation split keeps each dataset's episodes whole.
  const TrainingSet once = training_set_from_dataset(dataset, model.config());
  const TrainingSet twice = training_set_from_datasets({config.db_path, config.db_path}, model.config());
  ASSERT_EQ(twice.size(), 2 * once.size());
  EXPECT_EQ(twice.windows.size(), 2 * once.windows.size());
  const std::set<std::int64_t> episodes_once(once.episode.begin(), once.episode.end());
  const std::set<std::int64_t> episodes_twice(twice.episode.begin(), twice.episode.end());
  EXPECT_EQ(episodes_twice.size(), 2 * episodes_once.size());
  for (std::size_t i = 0; i < once.size(); ++i) {
    EXPECT_EQ(twice.reward[once.size() + i], once.reward[i]);
    EXPECT_EQ(twice.type[once.size() + i], once.type[i]);
  }
  EXPECT_THROW(training_set_from_datasets({}, model.config()), std::invalid_argument);
  // Running it again with the same target has nothing to do.
  EXPECT_EQ(collect(tiny_scenes(), config).actions_after, 20);
  // A second collection that also trains on this one: its last retraining saw both sets of windows.
  const auto second_dir = fresh_dir("tiny_also");
  CollectConfig second = tiny_collection(second_dir, 8);
  second.seed = 12;
  second.also_train_on = {config.db_path};
  collect(tiny_scenes(), second);
  const auto second_model = ManipulationModelHandle::load(second.db_path + ".model.pt");
  const nlohmann::json& report = second_model.metadata().extra["training"];
  EXPECT_EQ(report["train_samples"].get<int>() + report["validation_samples"].get<int>(), 8 + 20);
  EXPECT_EQ(second_model.metadata().extra["actions_at_training"], 8);
  std::filesystem::remove_all(second_dir);
  std::filesystem::remove_all(dir);
}

// Episodes alternate between the primary scene and the alternate ones, and every decision that is not
// random tries a drawn primitive when primitive_epsilon is 1: all four openings and both shifts appear.
TEST(Collect, AlternatesScenesAndExploresEveryPrimitive) {
  const auto dir = fresh_dir("alternate");
  CollectConfig config = tiny_collection(dir, 36);
  config.random_actions = 0;
  config.epsilon_zero_at = 0;
  config.episode_actions = 6;
  config.primitive_epsilon = 1.0;
  config.alternate_scenes = {{"mixed", 5}};
  sim::SimConfig mixed;
  mixed.scene.object_set = "mixed";
  mixed.scene.object_count = 5;
  mixed.camera.sensor_model = false;
  const std::vector<RobotFactory> robots = {tiny_scenes(), sim::sim_robot_factory(mixed)};
  EXPECT_THROW(collect(std::vector<RobotFactory>{tiny_scenes()}, config), std::invalid_argument);
  collect(robots, config);
  const Dataset dataset = Dataset::open(config.db_path, OpenMode::read_only);
  const auto episodes = dataset.episodes();
  ASSERT_GE(episodes.size(), 4u);
  for (std::size_t k = 0; k < episodes.size(); ++k) {
    EXPECT_EQ(episodes[k].info.object_set, k % 2 == 0 ? "blocks" : "mixed") << "episode " << k;
    EXPECT_EQ(episodes[k].info.object_count, k % 2 == 0 ? 6 : 5) << "episode " << k;
  }
  std::vector<int> tried(primitive_count, 0);
  for (const ActionRecord& a : dataset.actions()) {
    EXPECT_EQ(a.policy, "primitive");
    ++tried[static_cast<std::size_t>(index_of(a.action.primitive))];
  }
  for (int p = 0; p < primitive_count; ++p) EXPECT_GT(tried[static_cast<std::size_t>(p)], 0) << "primitive " << p;
  // A resume must use the same scenes.
  CollectConfig other = config;
  other.alternate_scenes = {{"novel", 5}};
  EXPECT_THROW(collect(robots, other), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

// The retraining at 8 actions runs beside the collection and is swapped in at 16; the last one (at 20)
// runs in the foreground, so the final checkpoint has seen everything.
TEST(Collect, BackgroundRetrainingIsSwappedInOneIntervalLater) {
  const auto dir = fresh_dir("background");
  const CollectConfig config = tiny_collection(dir, 20);
  ASSERT_TRUE(config.background_training);
  std::vector<std::pair<std::int64_t, std::string>> events;
  const CollectSummary summary = collect(tiny_scenes(), config, [&](const CollectProgress& p) {
    if (!p.event.empty()) events.emplace_back(p.actions, p.event);
  });
  EXPECT_EQ(summary.retrainings, 3);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].first, 16);
  EXPECT_NE(events[0].second.find("retrained on 8 windows"), std::string::npos) << events[0].second;
  EXPECT_EQ(events[1].first, 20);
  EXPECT_NE(events[1].second.find("retrained on 20 windows"), std::string::npos) << events[1].second;
  EXPECT_EQ(ManipulationModelHandle::load(config.db_path + ".model.pt").metadata().extra["actions_at_training"], 20);
  std::filesystem::remove_all(dir);
}

// Two threads, but nothing depends on their timing: the same seed gives the same actions, outcomes and
// final model; retraining in between (inline) acts with fresher models and gives another run.
TEST(Collect, BackgroundRetrainingIsReproducible) {
  const auto run = [](const std::string& name, bool background) {
    const auto dir = fresh_dir(name);
    CollectConfig config = tiny_collection(dir, 24);
    config.background_training = background;
    collect(tiny_scenes(), config);
    const Dataset dataset = Dataset::open(config.db_path, OpenMode::read_only);
    std::vector<double> values;
    for (const ActionRecord& a : dataset.actions()) {
      values.insert(values.end(), {a.action.pose.x, a.action.pose.y, a.action.pose.z, a.action.pose.a,
                                   static_cast<double>(index_of(a.action.primitive)), a.outcome.reward});
    }
    const auto model = ManipulationModelHandle::load(config.db_path + ".model.pt");
    const std::vector<float> windows(3 * 32 * 32, 0.4f);
    const WindowPrediction prediction = model.predict_windows(windows);
    values.insert(values.end(), prediction.rewards.begin(), prediction.rewards.end());
    std::filesystem::remove_all(dir);
    return values;
  };
  const auto first = run("reproducible-a", true);
  const auto second = run("reproducible-b", true);
  const auto inline_run = run("reproducible-inline", false);
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t i = 0; i < first.size(); ++i) EXPECT_EQ(first[i], second[i]) << "value " << i;
  EXPECT_NE(first, inline_run);
}

TEST(Collect, ResumesAfterSigkillOfTheCommand) {
  const auto dir = fresh_dir("kill");
  const std::string db = (dir / "data.db").string();
  std::ofstream(dir / "tiny.json") << ManipulationModelConfig::tiny().to_json().dump();
  const std::string command = std::string(PICKAHEAD_EXECUTABLE) +
                              " collect --objects blocks --count 6 --actions 40 --retrain-every 8 --episode-actions 12"
                              " --epochs 2 --rotations 4 --seed 5 --no-sensor-model --model-config " +
                              (dir / "tiny.json").string() + " --db " + db;
  const pid_t child = test::start_shell(command + " > /dev/null 2>&1");
  ASSERT_GT(child, 0);
  // Kill it as soon as it has written 10 actions, well before it is done.
  const bool ten_written = test::wait_until([&] {
    if (!std::filesystem::exists(db)) return false;
    try {
      return Dataset::open(db, OpenMode::read_only).action_count() >= 10;
    } catch (const std::exception&) {
      return false;  // the schema may not be there yet
    }
  });
  ASSERT_EQ(kill(child, SIGKILL), 0);
  ASSERT_EQ(test::wait_for_exit(child), 128 + SIGKILL) << "the collection ended before it was killed";
  ASSERT_TRUE(ten_written) << "fewer than 10 actions within " << test::hang_guard_s << " s";
  const std::int64_t at_kill = Dataset::open(db, OpenMode::read_only).action_count();
  ASSERT_GE(at_kill, 10);
  ASSERT_LT(at_kill, 40);

  ASSERT_EQ(std::system((command + " > /dev/null 2>&1").c_str()), 0);
  const Dataset dataset = Dataset::open(db, OpenMode::read_only);
  EXPECT_EQ(dataset.action_count(), 40);
  EXPECT_EQ(dataset.integrity_check(), "ok");
  // Steps are consecutive within each episode: nothing half-written, nothing duplicated.
  for (const Episode& e : dataset.episodes()) {
    int expected = 0;
    for (const ActionRecord& a : dataset.actions({.episode_id = e.id})) EXPECT_EQ(a.step, expected++);
  }
  EXPECT_TRUE(std::filesystem::exists(db + ".model.pt"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead

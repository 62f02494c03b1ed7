// Transition model training: pairs from a dataset, the allowed flips, a tiny training run that learns
// to remove grasped objects, and resume after SIGKILL of `pickahead train transition`.
#include <gtest/gtest.h>
#include <signal.h>
#include <torch/serialize.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "child_processes.hpp"
#include "pickahead/prediction/transition_predictor.hpp"
#include "learning_test_util.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/experiments/prediction_sequence.hpp"
#include "pickahead/sim/sim_robot.hpp"
#include "pickahead/learning/transition_pairs.hpp"
#include "pickahead/learning/transition_training.hpp"

namespace pickahead {
namespace {

std::filesystem::path fresh_dir(const std::string& name) { return fresh_test_dir("transition_" + name); }

constexpr double floor_depth_m = 0.35;
constexpr double cube_depth_m = 0.325;  // a 2.5 cm cube on the floor

// A 0.2 m bin image with a cube of side 0.025 m centred at image-plane point `cube` (if any).
OrthographicImage bin_with_cube(const ImagePoint* cube) {
  OrthographicImage image(200, 200, 1000.0, 0.22, 0.41);
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) {
      const ImagePoint p = image.point_of_pixel(u, v);
      const bool on_cube = cube && std::abs(p.x - cube->x) < 0.0125 && std::abs(p.y - cube->y) < 0.0125;
      image.at(u, v) = static_cast<float>(on_cube ? cube_depth_m : floor_depth_m);
    }
  }
  return image;
}

// Episodes of one grasp each at a cube: successful grasps (reward 1) remove it, failed ones do not.
void write_dataset(const std::string& path, int actions, std::uint64_t seed) {
  Dataset dataset = Dataset::open(path, OpenMode::create_or_open);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> position(-0.05, 0.05), yaw(-1.5, 1.5);
  for (int i = 0; i < actions; ++i) {
    const std::int64_t episode = dataset.begin_episode({"synthetic", 1, seed, "random"});
    const ImagePoint cube{position(rng), position(rng)};
    const bool success = i % 2 == 0;
    const OrthographicImage before = bin_with_cube(&cube);
    const OrthographicImage after = success ? bin_with_cube(nullptr) : before;
    ActionRecord record;
    record.episode_id = episode;
    record.step = 0;
    before.image_to_world(cube, record.action.pose.x, record.action.pose.y);
    record.action.pose.a = yaw(rng);
    record.action.primitive = Primitive::grasp_050;
    record.outcome.reward = success ? 1.0 : 0.0;
    record.policy = "random";
    dataset.record_action(record, before, after);
  }
}

double changed_l1_mm(const TransitionModelHandle& model, const TransitionPairs& pairs) {
  TransitionPredictor predictor(model, 2, 0);
  double sum = 0.0;
  int count = 0;
  constexpr std::size_t n = transition_window_px * transition_window_px;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    std::vector<float> before(pairs.before.begin() + static_cast<std::ptrdiff_t>(i * n),
                              pairs.before.begin() + static_cast<std::ptrdiff_t>((i + 1) * n));
    std::vector<float> after(pairs.after.begin() + static_cast<std::ptrdiff_t>(i * n),
                             pairs.after.begin() + static_cast<std::ptrdiff_t>((i + 1) * n));
    to_depths(before, model.config());
    to_depths(after, model.config());
    const auto prediction = predictor.predict(before, static_cast<Primitive>(pairs.primitive[i]), pairs.reward[i]);
    for (std::size_t p = 0; p < n; ++p) {
      if (std::abs(after[p] - before[p]) > 0.004) {
        sum += std::abs(prediction.most_probable[p] - after[p]) * 1000.0;
        ++count;
      }
    }
  }
  return count ? sum / count : 0.0;
}

TEST(TransitionPairs, WindowsOfBeforeAndAfterAroundTheAction) {
  const auto dir = fresh_dir("pairs");
  write_dataset((dir / "d.db").string(), 6, 1);
  const Dataset dataset = Dataset::open((dir / "d.db").string(), OpenMode::read_only);
  const TransitionModelConfig config = TransitionModelConfig::tiny(TransitionArchitecture::bicycle);
  const TransitionPairs pairs = transition_pairs_from_dataset(dataset, config);
  ASSERT_EQ(pairs.size(), 6u);
  constexpr std::size_t n = transition_window_px * transition_window_px;
  ASSERT_EQ(pairs.before.size(), 6 * n);
  const float cube = transition_value(static_cast<float>(cube_depth_m), 0.22, 0.41);
  const float floor = transition_value(static_cast<float>(floor_depth_m), 0.22, 0.41);
  for (std::size_t i = 0; i < 6; ++i) {
    const std::size_t centre = i * n + 32 * transition_window_px + 32;
    EXPECT_NEAR(pairs.before[centre], cube, 1e-4) << "the cube is at the window centre";
    EXPECT_NEAR(pairs.after[centre], pairs.reward[i] > 0.5 ? floor : cube, 1e-4);
    // 24 px (0.048 m) from the centre: on the floor and inside the image whatever the yaw.
    EXPECT_NEAR(pairs.before[i * n + 8 * transition_window_px + 32], floor, 1e-4) << "off the cube";
  }
  EXPECT_EQ(pairs.subset({2, 0}).reward, (std::vector<float>{pairs.reward[2], pairs.reward[0]}));
}

TEST(TransitionPairs, FlipsKeepTheShiftDirection) {
  EXPECT_EQ(allowed_flips(Primitive::grasp_025).size(), 4u);
  for (const WindowFlip f : allowed_flips(Primitive::shift_x)) EXPECT_FALSE(f.columns);
  for (const WindowFlip f : allowed_flips(Primitive::shift_y)) EXPECT_FALSE(f.rows);
  std::vector<float> w = {1, 2, 3, 4};  // 2 x 2
  flip_window(w.data(), 2, {true, false});
  EXPECT_EQ(w, (std::vector<float>{2, 1, 4, 3}));
  flip_window(w.data(), 2, {false, true});
  EXPECT_EQ(w, (std::vector<float>{4, 3, 2, 1}));
}

TEST(TrainTransition, TinyBicycleLearnsToRemoveGraspedObjects) {
  const auto dir = fresh_dir("tiny");
  write_dataset((dir / "d.db").string(), 48, 2);
  const Dataset dataset = Dataset::open((dir / "d.db").string(), OpenMode::read_only);
  TransitionModelConfig model = TransitionModelConfig::tiny(TransitionArchitecture::bicycle);
  const TransitionPairs pairs = transition_pairs_from_dataset(dataset, model);
  TransitionTrainingConfig training;
  training.batch_size = 16;
  training.epochs = 30;
  training.generator_learning_rate = 2e-3;
  training.discriminator_learning_rate = 5e-4;
  training.validation_fraction = 0.0;  // the tiny set is only to see learning happen
  training.grid_examples = 0;
  const double before_training = changed_l1_mm(TransitionModelHandle::create(model, 0), pairs);
  TransitionTrainingReport report;
  const auto trained = train_transition(pairs, model, training, {(dir / "t.pt").string(), "", {}, ""}, &report);
  ASSERT_EQ(report.epochs.size(), 30u);
  const double after_training = changed_l1_mm(trained, pairs);
  // The object is 25 mm high: predicting no change costs 25 mm on the changed pixels.
  EXPECT_LT(after_training, 12.0) << "before training " << before_training;
  EXPECT_LT(report.epochs.back().l1, report.epochs.front().l1);
  EXPECT_EQ(TransitionModelHandle::load((dir / "t.pt").string()).config(), model);
}

TEST(TrainTransition, EveryArchitectureTrainsAndPredicts) {
  const auto dir = fresh_dir("archs");
  write_dataset((dir / "d.db").string(), 16, 3);
  const Dataset dataset = Dataset::open((dir / "d.db").string(), OpenMode::read_only);
  for (const auto architecture : {TransitionArchitecture::pix2pix, TransitionArchitecture::vae}) {
    const TransitionModelConfig model = TransitionModelConfig::tiny(architecture);
    TransitionTrainingConfig training;
    training.batch_size = 8;
    training.epochs = 2;
    training.validation_fraction = 0.25;
    const std::string out = (dir / (to_string(architecture) + ".pt")).string();
    TransitionTrainingReport report;
    const auto trained = train_transition(transition_pairs_from_dataset(dataset, model), model, training,
                                          {out, out + "-grids", {}, ""}, &report);
    EXPECT_EQ(report.epochs.size(), 2u);
    EXPECT_GT(report.validation_pairs, 0u);
    EXPECT_TRUE(std::filesystem::exists(out + "-grids/epoch-002.png")) << to_string(architecture);
    EXPECT_GT(report.epochs.back().validation_l1_mm_window, 0.0);
  }
  // The evaluation command on both models: one JSON object on the last line with every metric.
  const std::string json_path = (dir / "eval.json").string();
  const std::string command = std::string(PICKAHEAD_EXECUTABLE) + " eval transition --db " + (dir / "d.db").string() +
                              " --models " + (dir / "pix2pix.pt").string() + " " + (dir / "vae.pt").string() +
                              " --samples 4 --out " + (dir / "eval").string() + " --json 2>/dev/null | tail -n 1 > " + json_path;
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::ifstream in(json_path);
  const nlohmann::json result = nlohmann::json::parse(in);
  EXPECT_GT(result.at("pairs").get<int>(), 0);
  for (const char* name : {"pix2pix", "vae", "nothing changes", "object removed"}) {
    const auto& m = result.at("models").at(name);
    for (const char* key : {"l1_mm_changed", "l1_mm_window", "within_1sigma", "within_2sigma", "spearman_sigma_error", "nll"}) {
      EXPECT_TRUE(m.contains(key)) << name << " has no " << key;
    }
  }
  // A baseline without a variance has a constant sigma (the floor): no rank correlation.
  EXPECT_TRUE(result.at("models").at("nothing changes").at("spearman_sigma_error").is_null());
  EXPECT_TRUE(std::filesystem::exists(dir / "eval" / "transition-grid.png"));
}

// Two datasets together: every pair of both, in order, and their episodes never share an id.
TEST(TransitionPairs, SeveralDatasetsKeepTheirEpisodesApart) {
  const auto dir = fresh_dir("several");
  write_dataset((dir / "a.db").string(), 5, 7);
  write_dataset((dir / "b.db").string(), 3, 8);
  const TransitionModelConfig config = TransitionModelConfig::tiny(TransitionArchitecture::bicycle);
  const TransitionPairs a = transition_pairs_from_dataset(Dataset::open((dir / "a.db").string(), OpenMode::read_only), config);
  const TransitionPairs b = transition_pairs_from_dataset(Dataset::open((dir / "b.db").string(), OpenMode::read_only), config);
  ASSERT_EQ(a.episode.front(), b.episode.front()) << "both databases number their episodes alike";
  const TransitionPairs both =
      transition_pairs_from_datasets({(dir / "a.db").string(), (dir / "b.db").string()}, config);
  ASSERT_EQ(both.size(), 8u);
  EXPECT_EQ(both.after_window(6), b.after_window(1));
  EXPECT_EQ(both.reward[5], b.reward[0]);
  std::set<std::int64_t> episodes(both.episode.begin(), both.episode.end());
  EXPECT_EQ(episodes.size(), 8u);
  const TransitionPairs alone = transition_pairs_from_datasets({(dir / "a.db").string()}, config);
  EXPECT_EQ(alone.episode, a.episode);
  EXPECT_EQ(alone.before, a.before);
  EXPECT_THROW(transition_pairs_from_datasets({}, config), std::invalid_argument);
}

// Fine-tuning starts from the given model's networks; repeated kinds lengthen the epoch.
TEST(TrainTransition, InitStartsFromTheGivenModelAndRepeatsLengthenTheEpoch) {
  const auto dir = fresh_dir("init");
  write_dataset((dir / "d.db").string(), 12, 5);
  const TransitionModelConfig model = TransitionModelConfig::tiny(TransitionArchitecture::bicycle);
  const TransitionPairs pairs = transition_pairs_from_dataset(Dataset::open((dir / "d.db").string(), OpenMode::read_only), model);
  const std::string start = (dir / "start.pt").string();
  TransitionMetadata start_metadata;
  start_metadata.config = model;
  TransitionModelHandle::create(model, 11).save(start, start_metadata);
  TransitionTrainingConfig training;
  training.batch_size = 2;
  training.epochs = 1;
  training.validation_fraction = 0.0;
  training.grid_examples = 0;
  training.generator_learning_rate = 1e-8;  // one epoch barely moves the weights
  training.discriminator_learning_rate = 1e-8;
  training.seed = 4;
  TransitionTrainingOutput output{(dir / "tuned.pt").string(), "", {}, start};
  TransitionTrainingReport report;
  const TransitionModelHandle tuned = train_transition(pairs, model, training, output, &report);
  EXPECT_EQ(report.epochs.front().steps, 6);  // 12 pairs, batch 2
  const TransitionModelHandle fresh = train_transition(pairs, model, training, {(dir / "fresh.pt").string(), "", {}, ""});
  const std::vector<float> window(transition_window_px * transition_window_px, static_cast<float>(floor_depth_m));
  const auto predicted = [&](const TransitionModelHandle& m) {
    return TransitionPredictor(m, 2, 0).predict(window, Primitive::grasp_050, 1.0).most_probable;
  };
  const std::vector<float> from_start = predicted(TransitionModelHandle::load(start));
  double tuned_difference = 0.0, fresh_difference = 0.0;
  const std::vector<float> a = predicted(tuned), b = predicted(fresh);
  for (std::size_t p = 0; p < window.size(); ++p) {
    tuned_difference = std::max(tuned_difference, static_cast<double>(std::abs(a[p] - from_start[p])));
    fresh_difference = std::max(fresh_difference, static_cast<double>(std::abs(b[p] - from_start[p])));
  }
  EXPECT_LT(tuned_difference, 1e-4) << "the fine-tuned model is not the one it started from";
  EXPECT_GT(fresh_difference, 1e-3);

  // Half the pairs are successful grasps: listed three times each, 6 + 18 = 24 pairs per epoch.
  training.successful_grasp_repeats = 3;
  TransitionTrainingReport repeated;
  train_transition(pairs, model, training, {(dir / "repeated.pt").string(), "", {}, ""}, &repeated);
  EXPECT_EQ(repeated.epochs.front().steps, 12);
  // Another init is another run: its checkpoint is not resumed by a run without it.
  TransitionTrainingOutput other_init = output;
  other_init.init_model_path = (dir / "fresh.pt").string();
  training.successful_grasp_repeats = 1;
  training.epochs = 2;
  std::filesystem::copy_file(output.model_path + ".checkpoint", (dir / "other.pt.checkpoint"),
                             std::filesystem::copy_options::overwrite_existing);
  other_init.model_path = (dir / "other.pt").string();
  EXPECT_THROW(train_transition(pairs, model, training, other_init), std::runtime_error);
}

// The evaluation of every pair of databases the models never saw, with the rows the loop patches.
TEST(EvalTransition, AllPairsOfSeveralDatabases) {
  const auto dir = fresh_dir("eval_all");
  write_dataset((dir / "a.db").string(), 6, 9);
  write_dataset((dir / "b.db").string(), 4, 10);
  std::ofstream(dir / "tiny.json") << TransitionModelConfig::tiny(TransitionArchitecture::bicycle).to_json().dump();
  const std::string model = (dir / "t.pt").string();
  ASSERT_EQ(std::system(("PICKAHEAD_TORCH_THREADS=1 " + std::string(PICKAHEAD_EXECUTABLE) +
                         " train transition --model bicycle --db " + (dir / "a.db").string() +
                         " --epochs 1 --batch 4 --model-config " + (dir / "tiny.json").string() + " --out " + model +
                         " > /dev/null 2>&1")
                            .c_str()),
            0);
  const std::string json_path = (dir / "eval.json").string();
  const std::string command = std::string(PICKAHEAD_EXECUTABLE) + " eval transition --all --db " +
                              (dir / "a.db").string() + " " + (dir / "b.db").string() + " --models " + model +
                              " --samples 3 --grid-rows 2 --change-threshold-mm 2 --keep-unchanged-variance --json "
                              "2>/dev/null | tail -n 1 > " + json_path;
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::ifstream in(json_path);
  const nlohmann::json result = nlohmann::json::parse(in);
  EXPECT_EQ(result.at("pairs").get<int>(), 10) << "every pair of both databases";
  EXPECT_TRUE(result.at("all_pairs").get<bool>());
  EXPECT_DOUBLE_EQ(result.at("change_threshold_mm").get<double>(), 2.0);
  EXPECT_FALSE(result.at("zero_variance_where_unchanged").get<bool>());
  for (const char* name : {"bicycle", "bicycle patched", "nothing changes", "object removed"}) {
    const auto& m = result.at("models").at(name);
    EXPECT_EQ(m.at("pairs").get<int>(), 10) << name;
    EXPECT_EQ(m.at("by_kind").at("successful_grasps").at("pairs").get<int>(), 5) << name;
  }
  // Without --all, the validation episodes of the model's training run on a.db: fewer pairs.
  const std::string held_out = std::string(PICKAHEAD_EXECUTABLE) + " eval transition --db " + (dir / "a.db").string() +
                               " --models " + model + " --samples 3 --grid-rows 0 --json 2>/dev/null | tail -n 1 > " +
                               json_path;
  ASSERT_EQ(std::system(held_out.c_str()), 0);
  std::ifstream in2(json_path);
  EXPECT_LT(nlohmann::json::parse(in2).at("pairs").get<int>(), 6);
}

// The epoch in progress (from 1) stored in a transition training checkpoint (training_checkpoint.hpp).
int checkpoint_epoch(const std::string& path) {
  torch::serialize::InputArchive archive;
  archive.load_from(path);
  c10::IValue state;
  if (!archive.try_read("state", state) || !state.isString()) throw std::runtime_error(path + ": no state");
  return nlohmann::json::parse(state.toStringRef()).at("epoch").get<int>();
}

TEST(TrainTransition, ResumesAfterSigkillOfTheCommandAndEndsAsAnUninterruptedRun) {
  const auto dir = fresh_dir("kill");
  const std::string db = (dir / "d.db").string();
  write_dataset(db, 24, 4);
  std::ofstream(dir / "tiny.json") << TransitionModelConfig::tiny(TransitionArchitecture::bicycle).to_json().dump();
  const auto command = [&](const std::string& out, int epochs) {
    return "PICKAHEAD_TORCH_THREADS=1 " + std::string(PICKAHEAD_EXECUTABLE) + " train transition --model bicycle --db " +
           db + " --epochs " + std::to_string(epochs) + " --batch 4 --seed 3 --grids " + (dir / "grids").string() +
           " --model-config " + (dir / "tiny.json").string() + " --out " + out + " > /dev/null 2>&1";
  };
  // The killed run is given more epochs than it could ever reach (the epochs are not part of a
  // checkpoint's identity), so that it is still running at its first checkpoint whatever the speed.
  const std::string killed = (dir / "killed.pt").string();
  const pid_t child = test::start_shell("env " + command(killed, 1000000));
  ASSERT_GT(child, 0);
  const bool checkpointed = test::wait_until([&] { return std::filesystem::exists(killed + ".checkpoint"); });
  ASSERT_EQ(kill(child, SIGKILL), 0);
  ASSERT_EQ(test::wait_for_exit(child), 128 + SIGKILL) << "the run ended before it was killed";
  ASSERT_TRUE(checkpointed) << "no checkpoint within " << test::hang_guard_s << " s";
  ASSERT_FALSE(std::filesystem::exists(killed));
  // Resumed to the end of the epoch after the one the checkpoint is in, and the same run uninterrupted.
  const int epochs = checkpoint_epoch(killed + ".checkpoint") + 1;

  ASSERT_EQ(std::system(command(killed, epochs).c_str()), 0);
  const std::string straight = (dir / "straight.pt").string();
  ASSERT_EQ(std::system(command(straight, epochs).c_str()), 0);
  const auto a = TransitionModelHandle::load(killed);
  const auto b = TransitionModelHandle::load(straight);
  EXPECT_TRUE(a.metadata().extra.at("training").at("resumed").get<bool>());
  // Seeded per step: the resumed run computes exactly what the uninterrupted one did.
  TransitionPredictor pa(a, 4, 9), pb(b, 4, 9);
  const std::vector<float> window(transition_window_px * transition_window_px, static_cast<float>(floor_depth_m));
  const auto ya = pa.predict(window, Primitive::grasp_050, 1.0);
  const auto yb = pb.predict(window, Primitive::grasp_050, 1.0);
  for (std::size_t p = 0; p < ya.sample_depths.size(); ++p) ASSERT_FLOAT_EQ(ya.sample_depths[p], yb.sample_depths[p]);
}

}  // namespace
}  // namespace pickahead

namespace pickahead {
namespace {

TEST(PredictSequence, PredictsSeveralStepsFromOneImageAndComparesWithTheTruth) {
  sim::SimConfig sim_config;
  sim_config.scene.object_set = "blocks";
  sim_config.scene.object_count = 6;
  sim_config.seed = 3;
  sim::SimRobot robot(sim_config);
  PredictionSequenceConfig config;
  config.steps = 3;
  config.samples = 4;
  config.policy.shifts = false;
  config.policy.empty_below_reward = 0.0;  // the untrained M's rewards are arbitrary
  config.policy.maps.rotations = 2;
  const PredictionSequence sequence =
      predict_sequence(robot, ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 1),
                       TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::bicycle), 2), config);
  ASSERT_EQ(sequence.steps.size(), 3u);
  EXPECT_EQ(sequence.steps[0].sigma_a, 0.0) << "no uncertainty before the first prediction";
  for (const PredictionStep& s : sequence.steps) {
    EXPECT_NE(s.predicted.data(), sequence.measured.data());
    EXPECT_GT(s.max_sigma_m, 0.0);
    EXPECT_GT(s.l1_mm, 0.0);
  }
  // Sigma^2 only grows between measurements.
  for (std::size_t p = 0; p < sequence.steps[0].variance_m2.size(); ++p) {
    ASSERT_LE(sequence.steps[0].variance_m2[p], sequence.steps[2].variance_m2[p]);
  }
  const nlohmann::json json = sequence.to_json();
  EXPECT_EQ(json.at("steps").size(), 3u);
  EXPECT_TRUE(json.at("steps").at(1).contains("sigma_a"));
  const RgbImage picture = sequence.picture();
  EXPECT_EQ(picture.width, 4 * sequence.measured.width() + 3 * 2);
}

}  // namespace
}  // namespace pickahead

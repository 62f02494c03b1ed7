// Data-parallel training (data_parallel.hpp): 2 ranks on 127.0.0.1 end with the weights of 1 process
// computing the same 2 shards one after another (micro_batches = 2), for M and T; the config checks;
// M's per-epoch checkpoint resumes to the weights of an uninterrupted run.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <torch/torch.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "learning_test_util.hpp"
#include "pickahead/core/atomic_file.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/learning/data_parallel.hpp"
#include "pickahead/learning/manipulation_training.hpp"
#include "pickahead/learning/transition_training.hpp"
#include "pickahead/models/manipulation_model.hpp"

extern char** environ;

namespace pickahead {
namespace {

int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof(address);
  bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address));
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  close(fd);
  return ntohs(address.sin_port);
}

pid_t start_worker(const std::vector<std::string>& arguments) {
  std::vector<std::string> strings{DATA_PARALLEL_WORKER};
  strings.insert(strings.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& s : strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, DATA_PARALLEL_WORKER, nullptr, nullptr, argv.data(), environ), 0);
  return pid;
}

int wait_worker(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::vector<torch::Tensor> load_weights(const std::filesystem::path& path) {
  std::vector<torch::Tensor> tensors;
  torch::load(tensors, path.string());
  return tensors;
}

double max_difference(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    worst = std::max(worst, (a[i].to(torch::kFloat64) - b[i].to(torch::kFloat64)).abs().max().item<double>());
  }
  return worst;
}

// The difference of the output of G the worker appends last.
double output_difference(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  return (a.back().to(torch::kFloat64) - b.back().to(torch::kFloat64)).abs().max().item<double>();
}

// T's weights agree only as far as they matter: weights whose effect an instance norm removes (conv
// biases before it, the weights on the spatially constant condition channels) get gradients of pure
// rounding noise, which Adam scales to full steps of its learning rate (2e-4 here, 4 steps). So T's
// test bounds those by the steps and demands 1e-5 of G's output.
constexpr double t_weight_bound = 4 * 2e-4 * 1.5;

// Trains `kind` with 2 ranks (micro_batches 1) and with 1 process (micro_batches 2 and 1).
struct Runs {
  std::vector<torch::Tensor> rank0, rank1, micro2, micro1;
};

Runs train_both_ways(const std::string& kind) {
  const auto dir = fresh_test_dir("data_parallel_" + kind);
  const std::string store = "tcp://127.0.0.1:" + std::to_string(free_port());
  const auto file = [&](const std::string& name) { return (dir / name).string(); };
  std::filesystem::create_directories(dir / "r0");
  std::filesystem::create_directories(dir / "r1");
  std::filesystem::create_directories(dir / "m2");
  std::filesystem::create_directories(dir / "m1");
  // Each rank its own work folder: only rank 0 may write there (rank 1's stays empty).
  const pid_t r0 = start_worker({kind, "2", "0", store, "1", file("r0.pt"), file("r0")});
  const pid_t r1 = start_worker({kind, "2", "1", store, "1", file("r1.pt"), file("r1")});
  EXPECT_EQ(wait_worker(r0), 0);
  EXPECT_EQ(wait_worker(r1), 0);
  const pid_t m2 = start_worker({kind, "1", "0", "", "2", file("m2.pt"), file("m2")});
  const pid_t m1 = start_worker({kind, "1", "0", "", "1", file("m1.pt"), file("m1")});
  EXPECT_EQ(wait_worker(m2), 0);
  EXPECT_EQ(wait_worker(m1), 0);
  if (kind != "manipulation") {
    EXPECT_TRUE(std::filesystem::is_empty(dir / "r1")) << "rank 1 wrote files";
  }
  return {load_weights(file("r0.pt")), load_weights(file("r1.pt")), load_weights(file("m2.pt")), load_weights(file("m1.pt"))};
}

TEST(DataParallel, ShardsAreContiguousAndDifferByAtMostOne) {
  for (std::size_t batch : {2u, 7u, 32u, 33u}) {
    for (int shards : {1, 2, 3, 4}) {
      std::size_t next = 0, smallest = batch, largest = 0;
      for (int s = 0; s < shards; ++s) {
        const ShardRange r = shard_range(batch, shards, s);
        EXPECT_EQ(r.begin, next);
        next = r.end;
        smallest = std::min(smallest, r.size());
        largest = std::max(largest, r.size());
      }
      EXPECT_EQ(next, batch);
      EXPECT_LE(largest - smallest, 1u) << batch << " in " << shards;
    }
  }
}

TEST(DataParallel, ConfigErrorsNameTheFieldAndTheValue) {
  const auto message = [](const DataParallelConfig& c) {
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({0, 0, ""}).find("data_parallel.world_size = 0"), std::string::npos) << message({0, 0, ""});
  EXPECT_NE(message({2, 2, "tcp://127.0.0.1:1234"}).find("data_parallel.rank = 2"), std::string::npos);
  EXPECT_NE(message({2, -1, "tcp://127.0.0.1:1234"}).find("data_parallel.rank = -1"), std::string::npos);
  EXPECT_NE(message({2, 0, ""}).find("data_parallel.store"), std::string::npos);
  EXPECT_NE(message({2, 0, "127.0.0.1:1234"}).find("data_parallel.store = \"127.0.0.1:1234\""), std::string::npos);
  EXPECT_NE(message({2, 0, "tcp://host:99999"}).find("99999"), std::string::npos);
  EXPECT_NE(message({2, 0, "tcp://host:x"}).find("\"x\""), std::string::npos);
  EXPECT_EQ(message({2, 1, "tcp://10.0.0.1:29500"}), "no error");
  EXPECT_EQ(parse_store_address("tcp://10.0.0.1:29500").host, "10.0.0.1");
  EXPECT_EQ(parse_store_address("tcp://10.0.0.1:29500").port, 29500);
}

TEST(DataParallel, MicroBatchesAreAConfigFieldAndMustLeaveTwoSamplesAShard) {
  EXPECT_EQ(ManipulationTrainingConfig{}.micro_batches, 1);
  EXPECT_EQ(read_config<ManipulationTrainingConfig>({{"micro_batches", 4}}, "training").micro_batches, 4);
  EXPECT_THROW(read_config<ManipulationTrainingConfig>({{"micro_batches", 0}}, "training"), ConfigError);
  EXPECT_EQ(read_config<TransitionTrainingConfig>({{"micro_batches", 3}}, "training").micro_batches, 3);
  ManipulationTrainingConfig config;
  config.batch_size = 6;
  config.micro_batches = 4;  // shards of 1 or 2 samples: BatchNorm needs 2
  TrainingSet set;
  set.append(std::vector<float>(32 * 32, 0.2f), Primitive::grasp_050, 1.0, 1, 0);
  try {
    train_manipulation(ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 1), set, config);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("training.batch_size = 6"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("training.micro_batches = 4"), std::string::npos) << e.what();
  }
}

TEST(DataParallel, TwoRanksEqualOneProcessWithTwoMicroBatchesForM) {
  const Runs runs = train_both_ways("manipulation");
  EXPECT_EQ(max_difference(runs.rank0, runs.rank1), 0.0);  // the ranks agree exactly
  EXPECT_LT(max_difference(runs.rank0, runs.micro2), 1e-5);
  // Per-shard BatchNorm statistics and dropout: one shard is another training (the test can tell).
  EXPECT_GT(max_difference(runs.micro2, runs.micro1), 1e-4);
}

TEST(DataParallel, TwoRanksEqualOneProcessWithTwoMicroBatchesForBicycleT) {
  const Runs runs = train_both_ways("bicycle");
  EXPECT_EQ(max_difference(runs.rank0, runs.rank1), 0.0);
  EXPECT_LT(output_difference(runs.rank0, runs.micro2), 1e-5);
  EXPECT_LT(max_difference(runs.rank0, runs.micro2), t_weight_bound);
  // T has no batch statistics and its draws are made for the whole batch: shards change only the
  // order of additions, even against a single shard.
  EXPECT_LT(output_difference(runs.micro2, runs.micro1), 1e-5);
}

TEST(DataParallel, TwoRanksEqualOneProcessWithTwoMicroBatchesForPix2pixT) {
  const Runs runs = train_both_ways("pix2pix");
  EXPECT_EQ(max_difference(runs.rank0, runs.rank1), 0.0);
  EXPECT_LT(output_difference(runs.rank0, runs.micro2), 1e-5);
  EXPECT_LT(max_difference(runs.rank0, runs.micro2), t_weight_bound);
}

std::vector<torch::Tensor> weights_of(const ManipulationModelHandle& handle) {
  std::vector<torch::Tensor> tensors;
  for (const auto& p : torch_module(handle)->parameters()) tensors.push_back(p.detach().clone());
  for (const auto& b : torch_module(handle)->buffers()) tensors.push_back(b.detach().clone());
  return tensors;
}

TrainingSet small_set() {
  TrainingSet set;
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<float> noise(0.0f, 0.05f);
  for (int i = 0; i < 40; ++i) {
    std::vector<float> window(32 * 32);
    for (auto& v : window) v = (i % 2 ? 0.2f : 0.5f) + noise(rng);
    set.append(window, Primitive::grasp_050, i % 2 ? 0.0 : 1.0, 1, i % 5);
  }
  return set;
}

ManipulationModelConfig tiny_with_dropout() {
  ManipulationModelConfig tiny = ManipulationModelConfig::tiny();
  tiny.dropout = 0.2;
  return tiny;
}

void clear_seconds(TrainingReport& report) {
  for (auto& e : report.epochs) e.seconds = 0.0;
}

TEST(DataParallel, OneMicroBatchIsTheTrainingWithoutDataParallelism) {
  ManipulationTrainingConfig config;
  config.batch_size = 8;
  config.max_epochs = 2;
  config.seed = 3;
  const ManipulationModelHandle plain = ManipulationModelHandle::create(tiny_with_dropout(), 2);
  TrainingReport a = train_manipulation(plain, small_set(), config);
  ProcessGroup alone(DataParallelConfig{});
  ManipulationTrainingRun run;
  run.parallel = &alone;
  const ManipulationModelHandle through_group = ManipulationModelHandle::create(tiny_with_dropout(), 2);
  TrainingReport b = train_manipulation(through_group, small_set(), config, {}, {}, run);
  EXPECT_EQ(max_difference(weights_of(plain), weights_of(through_group)), 0.0);
  clear_seconds(a);
  clear_seconds(b);
  EXPECT_EQ(a.to_json(), b.to_json()) << a.to_json().dump() << "\n" << b.to_json().dump();
}

TEST(DataParallel, ManipulationCheckpointResumesToTheUninterruptedWeights) {
  const auto dir = fresh_test_dir("manipulation_checkpoint");
  ManipulationTrainingConfig config;
  config.batch_size = 8;
  config.max_epochs = 4;
  config.patience = 10;
  config.micro_batches = 2;  // BatchNorm buffers per shard and dropout seeded per step: both resume
  config.seed = 9;
  const ManipulationModelHandle whole = ManipulationModelHandle::create(tiny_with_dropout(), 2);
  TrainingReport uninterrupted = train_manipulation(whole, small_set(), config);

  ManipulationTrainingRun run;
  run.checkpoint_path = (dir / "m.checkpoint").string();
  ManipulationTrainingConfig first = config;
  first.max_epochs = 2;  // "killed" after epoch 2
  const ManipulationModelHandle killed = ManipulationModelHandle::create(tiny_with_dropout(), 2);
  EXPECT_FALSE(train_manipulation(killed, small_set(), first, {}, {}, run).resumed);
  ASSERT_TRUE(std::filesystem::exists(run.checkpoint_path));
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {  // no temporary file left
    EXPECT_FALSE(is_temporary_of(entry.path(), run.checkpoint_path)) << entry.path();
  }
  torch::manual_seed(12345);  // whatever the process drew since: the checkpoint holds the random state
  const ManipulationModelHandle restarted = ManipulationModelHandle::create(tiny_with_dropout(), 77);
  TrainingReport resumed = train_manipulation(restarted, small_set(), config, {}, {}, run);
  EXPECT_TRUE(resumed.resumed);
  EXPECT_EQ(max_difference(weights_of(whole), weights_of(restarted)), 0.0);
  clear_seconds(uninterrupted);
  clear_seconds(resumed);
  resumed.resumed = false;
  EXPECT_EQ(uninterrupted.to_json(), resumed.to_json());

  ManipulationTrainingConfig other = config;
  other.learning_rate = 1e-3;
  EXPECT_THROW(train_manipulation(restarted, small_set(), other, {}, {}, run), std::runtime_error);
}

}  // namespace
}  // namespace pickahead

#include "pickahead/learning/data_parallel.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <chrono>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>

#include "data_parallel_tensors.hpp"
#include "pickahead/core/config.hpp"

namespace pickahead {

namespace {

constexpr int max_world_size = 65536;
constexpr const char* tcp_scheme = "tcp://";

std::string quoted(const std::string& s) { return "\"" + s + "\""; }

bool is_loopback(const std::string& host) { return host == "localhost" || host.rfind("127.", 0) == 0; }

// The interface Gloo's pairs bind to. On one machine the loopback; across machines this machine's
// address: the interface named by GLOO_SOCKET_IFNAME (PyTorch's variable), else the address the
// hostname resolves to.
std::shared_ptr<::gloo::transport::Device> gloo_device(const std::string& store_host, int rank) {
  if (is_loopback(store_host)) return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  if (const char* interface = std::getenv("GLOO_SOCKET_IFNAME"); interface != nullptr && *interface != '\0') {
    return c10d::ProcessGroupGloo::createDeviceForInterface(interface);
  }
  if (rank == 0) return c10d::ProcessGroupGloo::createDeviceForHostname(store_host);
  return c10d::ProcessGroupGloo::createDefaultDevice();
}

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

}  // namespace

StoreAddress parse_store_address(const std::string& store) {
  const std::string field = "data_parallel.store = " + quoted(store);
  if (store.rfind(tcp_scheme, 0) != 0) throw ConfigError(field + ": expected tcp://HOST:PORT (rank 0's address)");
  const std::string rest = store.substr(std::string(tcp_scheme).size());
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) throw ConfigError(field + ": expected tcp://HOST:PORT (no HOST:PORT)");
  StoreAddress address;
  address.host = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1);
  char* end = nullptr;
  const long value = port.empty() ? 0 : std::strtol(port.c_str(), &end, 10);
  if (port.empty() || *end != '\0' || value < 1 || value > 65535) {
    throw ConfigError(field + ": the port " + quoted(port) + " is not a number in 1 .. 65535");
  }
  address.port = static_cast<int>(value);
  return address;
}

void DataParallelConfig::validate() const {
  if (world_size < 1 || world_size > max_world_size) {
    throw ConfigError("data_parallel.world_size = " + std::to_string(world_size) + " must be in 1 .. " +
                      std::to_string(max_world_size));
  }
  if (rank < 0 || rank >= world_size) {
    throw ConfigError("data_parallel.rank = " + std::to_string(rank) + " must be in 0 .. world_size - 1 = " +
                      std::to_string(world_size - 1));
  }
  if (!(timeout_s > 0.0)) throw ConfigError("data_parallel.timeout_s = " + std::to_string(timeout_s) + " must be > 0");
  if (world_size > 1 && store.empty()) {
    throw ConfigError("data_parallel.store = \"\" with data_parallel.world_size = " + std::to_string(world_size) +
                      ": give rank 0's address as tcp://HOST:PORT");
  }
  if (!store.empty()) parse_store_address(store);
}

ShardRange shard_range(std::size_t batch_size, int shards, int shard) {
  if (shards < 1 || shard < 0 || shard >= shards) {
    throw std::invalid_argument("shard_range: shard " + std::to_string(shard) + " of " + std::to_string(shards));
  }
  const auto n = static_cast<std::size_t>(shards), s = static_cast<std::size_t>(shard);
  const std::size_t base = batch_size / n, larger = batch_size % n;
  const std::size_t begin = s * base + std::min(s, larger);
  return {begin, begin + base + (s < larger ? 1 : 0)};
}

class ProcessGroup::Impl {
 public:
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;

  void wait(const c10::intrusive_ptr<c10d::Work>& work, const char* what) const {
    try {
      work->wait();
    } catch (const std::exception& e) {
      // A peer that died or hangs: the message names the collective, the details follow.
      throw std::runtime_error(std::string("data parallel ") + what + " failed (another rank died or timed out?): " +
                               first_line(e.what()));
    }
  }
};

ProcessGroup::ProcessGroup(const DataParallelConfig& config) : config_(config) {
  config_.validate();
  if (!config_.distributed()) return;
  const StoreAddress address = parse_store_address(config_.store);
  const auto timeout = std::chrono::milliseconds(static_cast<long long>(config_.timeout_s * 1000.0));
  impl_ = std::make_unique<Impl>();
  try {
    c10d::TCPStoreOptions options;
    options.port = static_cast<std::uint16_t>(address.port);
    options.isServer = config_.rank == 0;
    options.numWorkers = static_cast<std::size_t>(config_.world_size);
    options.waitWorkers = true;  // the server's constructor returns once every rank has connected
    options.timeout = timeout;
    impl_->store = c10::make_intrusive<c10d::TCPStore>(address.host, options);
    auto gloo_options = c10d::ProcessGroupGloo::Options::create(timeout);
    gloo_options->devices.push_back(gloo_device(address.host, config_.rank));
    impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, config_.rank, config_.world_size,
                                                               gloo_options);
  } catch (const std::exception& e) {
    throw std::runtime_error("rank " + std::to_string(config_.rank) + " of " + std::to_string(config_.world_size) +
                             ": cannot form the process group at " + config_.store + " within " +
                             std::to_string(static_cast<long long>(config_.timeout_s)) + " s: " + first_line(e.what()));
  }
}

ProcessGroup::~ProcessGroup() = default;

ShardAssignment ProcessGroup::shards(int micro_batches) const {
  return {config_.world_size * micro_batches, config_.rank * micro_batches, micro_batches};
}

void ProcessGroup::allreduce_sum(std::vector<double>& values) {
  if (!impl_ || values.empty()) return;
  torch::Tensor t = torch::from_blob(values.data(), {static_cast<std::int64_t>(values.size())}, torch::kFloat64);
  data_parallel::allreduce_sum(*this, {t});
}

void ProcessGroup::broadcast_from_rank0(std::vector<double>& values) {
  if (!impl_ || values.empty()) return;
  torch::Tensor t = torch::from_blob(values.data(), {static_cast<std::int64_t>(values.size())}, torch::kFloat64);
  data_parallel::broadcast_from_rank0(*this, {t});
}

void ProcessGroup::barrier() {
  if (!impl_) return;
  impl_->wait(impl_->group->barrier(), "barrier");
}

namespace data_parallel {

namespace {

// Runs `collective` on one flat buffer per dtype holding all `tensors`, then copies the results back.
template <typename Collective>
void packed(const std::vector<torch::Tensor>& tensors, Collective&& collective) {
  torch::NoGradGuard no_grad;
  std::map<c10::ScalarType, std::vector<torch::Tensor>> by_type;
  for (const auto& t : tensors) {
    if (t.defined() && t.numel() > 0) by_type[t.scalar_type()].push_back(t);
  }
  for (auto& [type, group] : by_type) {
    std::vector<torch::Tensor> flat;
    for (const auto& t : group) flat.push_back(t.reshape({-1}));
    torch::Tensor buffer = group.size() == 1 ? flat.front().clone() : torch::cat(flat);
    collective(buffer);
    std::int64_t offset = 0;
    for (auto& t : group) {
      t.view({-1}).copy_(buffer.narrow(0, offset, t.numel()));
      offset += t.numel();
    }
  }
}

}  // namespace

void allreduce_sum(ProcessGroup& group, const std::vector<torch::Tensor>& tensors) {
  ProcessGroup::Impl* impl = group.impl();
  if (impl == nullptr) return;
  packed(tensors, [&](torch::Tensor& buffer) {
    std::vector<at::Tensor> list{buffer};
    impl->wait(impl->group->allreduce(list), "allreduce");
  });
}

void broadcast_from_rank0(ProcessGroup& group, const std::vector<torch::Tensor>& tensors) {
  ProcessGroup::Impl* impl = group.impl();
  if (impl == nullptr) return;
  packed(tensors, [&](torch::Tensor& buffer) {
    std::vector<at::Tensor> list{buffer};
    c10d::BroadcastOptions options;
    options.rootRank = 0;
    impl->wait(impl->group->broadcast(list, options), "broadcast");
  });
}

void broadcast_module(ProcessGroup& group, const torch::nn::Module& module) {
  if (group.impl() == nullptr) return;
  std::vector<torch::Tensor> tensors = module.parameters();
  for (const auto& b : module.buffers()) tensors.push_back(b);
  broadcast_from_rank0(group, tensors);
}

void allreduce_gradients(ProcessGroup& group, const std::vector<torch::Tensor>& parameters) {
  if (group.impl() == nullptr) return;
  std::vector<torch::Tensor> gradients;
  for (const auto& p : parameters) {
    if (p.grad().defined()) gradients.push_back(p.grad());
  }
  allreduce_sum(group, gradients);
}

ShardedBuffers::ShardedBuffers(const torch::nn::Module& module, const ShardAssignment& shards, ProcessGroup* group)
    : buffers_(module.buffers()), shards_(shards), group_(group) {
  torch::NoGradGuard no_grad;
  if (shards_.count > 1) {
    for (const auto& b : buffers_) before_.push_back(b.clone());
  }
}

void ShardedBuffers::before_shard() {
  torch::NoGradGuard no_grad;
  for (std::size_t i = 0; i < before_.size(); ++i) buffers_[i].copy_(before_[i]);
}

void ShardedBuffers::after_shard() {
  if (shards_.count == 1) return;  // the buffers are this process's only shard
  torch::NoGradGuard no_grad;
  if (sum_.empty()) {
    for (const auto& b : buffers_) sum_.push_back(b.clone());
  } else {
    for (std::size_t i = 0; i < buffers_.size(); ++i) sum_[i].add_(buffers_[i]);
  }
}

void ShardedBuffers::finish() {
  torch::NoGradGuard no_grad;
  const auto divide = [](torch::Tensor& t, std::int64_t n) {
    // Integer buffers (num_batches_tracked) are equal in every shard: their sum divides exactly.
    if (t.is_floating_point()) t.div_(static_cast<double>(n));
    else t.div_(n, "trunc");
  };
  for (std::size_t i = 0; i < sum_.size(); ++i) {
    divide(sum_[i], shards_.count);
    buffers_[i].copy_(sum_[i]);
  }
  if (group_ != nullptr && group_->world_size() > 1) {
    allreduce_sum(*group_, buffers_);
    for (auto& b : buffers_) divide(b, group_->world_size());
  }
}

namespace {

// splitmix64: neighbouring (step, shard) pairs get unrelated seeds.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

ShardRandomness::ShardRandomness(std::uint64_t step_seed)
    : step_seed_(step_seed), saved_state_(at::detail::getDefaultCPUGenerator().get_state()) {}

ShardRandomness::~ShardRandomness() { at::Generator(at::detail::getDefaultCPUGenerator()).set_state(saved_state_); }

void ShardRandomness::seed_shard(int shard) const {
  torch::manual_seed(mix(step_seed_ ^ mix(static_cast<std::uint64_t>(shard))));
}

}  // namespace data_parallel

}  // namespace pickahead

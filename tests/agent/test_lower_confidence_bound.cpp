// The lower confidence bound (eq. 8) on hand-made maps and a hand-made sigma_a, and the learned policy
// using it on observations with a variance.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <random>
#include <tuple>
#include <vector>

#include "hand_made_maps.hpp"
#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/rewards/reward_uncertainty.hpp"
#include "pickahead/models/manipulation_model.hpp"

namespace pickahead {
namespace {

using test::bin_image;
using test::HandMade;
using test::same_index;
using test::test_bin;
using test::test_blocks;

// sigma_a^2 of a cell from a table (0 elsewhere), counting the cells asked about.
struct TableUncertainty {
  std::map<std::tuple<int, int, int, int>, float> variance;
  const RewardMaps* dense_maps = nullptr;  // with `dense`: every cell's variance in the maps' layout
  std::vector<float> dense;
  std::size_t asked = 0;
  static std::tuple<int, int, int, int> key(const MapIndex& i) { return {i.rotation, index_of(i.primitive), i.v, i.u}; }
  ActionUncertainty with_alpha(double alpha, int initial_candidates = 16) {
    return {alpha, initial_candidates, [this](const std::vector<MapIndex>& cells) {
              asked += cells.size();
              std::vector<float> out;
              for (const auto& c : cells) {
                if (dense_maps != nullptr) {
                  out.push_back(dense[dense_maps->offset(c.rotation, index_of(c.primitive), primitive_count, c.v, c.u)]);
                  continue;
                }
                const auto it = variance.find(key(c));
                out.push_back(it == variance.end() ? 0.0f : it->second);
              }
              return out;
            }};
  }
};

TEST(LowerConfidenceBound, AnUncertainPeakLosesToASureRunnerUp) {
  HandMade h;
  const MapIndex peak = h.central(4, Primitive::grasp_050, 2, 1);
  const MapIndex sure = h.central(7, Primitive::grasp_070, -3, 2);
  h.reward(peak) = 0.9f;
  h.reward(sure) = 0.8f;
  TableUncertainty table;
  table.variance[TableUncertainty::key(peak)] = 0.09f;    // sigma 0.3: lower bound 0.6
  table.variance[TableUncertainty::key(sure)] = 0.0004f;  // sigma 0.02: lower bound 0.78
  LearnedPolicyConfig config;
  std::mt19937_64 rng(1);
  const ActionUncertainty lcb = table.with_alpha(1.0);
  const auto decision = choose_from_maps(h.maps, h.image, h.bin, 0, config, rng, {}, &lcb);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, sure));
  ASSERT_TRUE(decision->sigma.has_value());
  EXPECT_NEAR(*decision->sigma, 0.02, 1e-6);
  EXPECT_NEAR(decision->lower_bound, 0.78, 1e-6);
  EXPECT_FLOAT_EQ(static_cast<float>(decision->estimated_reward), 0.8f);
  // Only a few candidates needed a sigma_a: every other cell has psi = 0.1 < 0.78.
  EXPECT_LE(table.asked, 2u * 16u);  // one block of grasps and one of shifts

  const ActionUncertainty blind = table.with_alpha(0.0);
  const auto greedy = choose_from_maps(h.maps, h.image, h.bin, 0, config, rng, {}, &blind);
  ASSERT_TRUE(greedy.has_value());
  EXPECT_TRUE(same_index(greedy->index, peak));
  EXPECT_NEAR(*greedy->sigma, 0.3, 1e-6);
  const auto plain = choose_from_maps(h.maps, h.image, h.bin, 0, config, rng);
  EXPECT_TRUE(same_index(plain->index, peak));
  EXPECT_FALSE(plain->sigma.has_value());
}

// Random maps and sigmas: the lazy search (blocks from 1 candidate) chooses what evaluating thousands
// of candidates chooses (every cell whose reward could compete: the others have psi <= 0.5, below the
// lower bounds of the few high cells), for greedy and top_n; and it asks for far fewer sigmas.
TEST(LowerConfidenceBound, LazyChoiceEqualsAnExhaustiveOne) {
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    HandMade h;
    std::mt19937_64 draw(seed);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    TableUncertainty table;
    table.dense_maps = &h.maps;
    table.dense.resize(h.maps.rewards.size());
    for (std::size_t k = 0; k < h.maps.rewards.size(); ++k) {
      h.maps.rewards[k] = 0.5f * unit(draw) * unit(draw) + (unit(draw) < 0.002f ? 0.45f : 0.0f);
      table.dense[k] = 0.04f * unit(draw) * unit(draw);  // sigma up to 0.2
    }
    LearnedPolicyConfig config;
    config.selection = seed % 2 ? ActionSelection::top_n : ActionSelection::greedy;
    const double alpha = 0.5 + 0.25 * static_cast<double>(seed % 4);
    const ActionUncertainty lazy = table.with_alpha(alpha, 1);
    std::mt19937_64 rng_lazy(seed), rng_all(seed);
    const auto a = choose_from_maps(h.maps, h.image, h.bin, 0, config, rng_lazy, {}, &lazy);
    const std::size_t lazy_asked = table.asked;
    table.asked = 0;
    const ActionUncertainty many = table.with_alpha(alpha, 4096);
    const auto b = choose_from_maps(h.maps, h.image, h.bin, 0, config, rng_all, {}, &many);
    ASSERT_TRUE(a.has_value() && b.has_value()) << seed;
    EXPECT_TRUE(same_index(a->index, b->index)) << seed;
    EXPECT_DOUBLE_EQ(a->lower_bound, b->lower_bound) << seed;
    EXPECT_GT(a->lower_bound, 0.5) << seed << ": a cell left out could have competed";
    EXPECT_LT(lazy_asked * 10, table.asked) << seed;
  }
}

TEST(LowerConfidenceBound, ThresholdsCompareLowerBounds) {
  HandMade h;
  const MapIndex grasp = h.central(3, Primitive::grasp_050);
  h.reward(grasp) = 0.7f;
  TableUncertainty table;
  table.variance[TableUncertainty::key(grasp)] = 0.25f;  // sigma 0.5: lower bound 0.2, below 0.3
  LearnedPolicyConfig config;
  config.shifts = false;
  std::mt19937_64 rng(1);
  EXPECT_TRUE(choose_from_maps(h.maps, h.image, h.bin, 0, config, rng).has_value());
  const ActionUncertainty lcb = table.with_alpha(1.0);
  EXPECT_FALSE(choose_from_maps(h.maps, h.image, h.bin, 0, config, rng, {}, &lcb).has_value());

  // multiple: a grasp counts as succeeding only when its lower bound reaches multiple_min_grasp_reward.
  HandMade m;
  const MapIndex two = m.central(2, Primitive::grasp_086, 1, 1);
  const MapIndex one = m.central(5, Primitive::grasp_050, -2, 0);
  m.reward(two) = 0.8f;
  m.reward(one) = 0.8f;
  m.set_types(two.rotation, two.v, two.u, 0.1f, 0.1f, 0.8f);
  TableUncertainty uncertain_two;
  uncertain_two.variance[TableUncertainty::key(two)] = 0.09f;  // 0.8 - 0.3 < 0.6
  LearnedPolicyConfig multiple;
  multiple.objective = GraspObjective::multiple;
  EXPECT_TRUE(same_index(choose_from_maps(m.maps, m.image, m.bin, 0, multiple, rng)->index, two));
  const ActionUncertainty multiple_lcb = uncertain_two.with_alpha(1.0);
  EXPECT_TRUE(same_index(choose_from_maps(m.maps, m.image, m.bin, 0, multiple, rng, {}, &multiple_lcb)->index, one));
}

TEST(LowerConfidenceBound, TheLearnedPolicyUsesItOnObservationsWithVariance) {
  const BinGeometry bin = test_bin();
  Observation observation = Observation::measured(bin_image(bin, test_blocks(bin)), 0, bin);
  LearnedPolicyConfig config;
  config.maps.rotations = 2;
  config.empty_below_reward = 0.0;
  config.shifts = false;
  const auto model = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3);
  LearnedPolicy policy(model, config);
  std::mt19937_64 rng(4);
  const auto measured = policy.decide(observation, rng);
  ASSERT_TRUE(measured.has_value());
  EXPECT_EQ(measured->estimated_sigma, 0.0) << "a measured image has sigma_a = 0";
  // The same image with a large variance everywhere: sigma_a as reward_variance_exact gives it.
  observation.source = ImageSource::predicted;
  observation.steps_since_image = 1;
  observation.variance_m2.assign(observation.image.data().size(), 1e-4f);
  const auto predicted = policy.decide(observation, rng);
  ASSERT_TRUE(predicted.has_value());
  ASSERT_TRUE(predicted->estimated_sigma.has_value());
  const MapIndex chosen = policy.last_decision()->index;
  const std::vector<float> exact =
      reward_variance_exact(model, observation.image, observation.variance_m2, config.maps, {chosen});
  EXPECT_GT(exact.front(), 0.0f);
  EXPECT_NEAR(*predicted->estimated_sigma, std::sqrt(exact.front()), 1e-6);
}


}  // namespace
}  // namespace pickahead

#pragma once
// Training pairs of the transition model T from the dataset (paper IV-A: (s_t, p_t, r_t, s_t+1)): for
// every executed action, the 64 x 64 windows over 0.128 m of its before and after images at the action's
// pose, aligned with the gripper, in T's value range [-1, 1], with the primitive and the reward.
// LibTorch-free.

#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "pickahead/data/dataset.hpp"
#include "pickahead/models/transition_config.hpp"

namespace pickahead {

struct TransitionPairs {
  std::vector<float> before;            // [n, 64, 64] values in [-1, 1] (transition_value), row-major
  std::vector<float> after;             // [n, 64, 64]
  std::vector<std::int64_t> primitive;  // [n] index_of(Primitive)
  std::vector<float> reward;            // [n] in [0, 1]
  std::vector<std::int64_t> episode;    // [n] episode id (for the split)
  std::vector<std::int64_t> action_id;  // [n] row id in the dataset

  std::size_t size() const { return reward.size(); }
  void append(const std::vector<float>& before_window, const std::vector<float>& after_window, Primitive p,
              double reward_value, std::int64_t episode_id, std::int64_t action);
  // Pair i's windows (a copy of its 64 x 64 values).
  std::vector<float> before_window(std::size_t i) const { return window(before, i); }
  std::vector<float> after_window(std::size_t i) const { return window(after, i); }
  // The pairs at `indices`, in that order.
  TransitionPairs subset(const std::vector<std::int64_t>& indices) const;

 private:
  static std::vector<float> window(const std::vector<float>& windows, std::size_t i);
};

// Indices of up to `count` pairs for pictures: successful grasps (reward >= 0.5) first, then failed
// grasps and shifts (a quarter each at most), each spread evenly over the pairs.
std::vector<std::size_t> representative_pairs(const TransitionPairs& pairs, int count);

// The before or after window of an action, as T sees it.
std::vector<float> transition_window(const OrthographicImage& image, const Pose& action_pose,
                                     const TransitionModelConfig& config);

// Every executed (not refused) action. on_progress(done, total) is called now and then (decoding the
// images takes most of the time: ~2 ms per image).
TransitionPairs transition_pairs_from_dataset(const Dataset& dataset, const TransitionModelConfig& config,
                                              const std::function<void(std::size_t, std::size_t)>& on_progress = {});

// Appends `more` to `pairs`. Episode ids of `more` are shifted past the largest of `pairs`, so that
// episodes of different datasets never share an id (the split by episode keeps them apart); appending
// to an empty set keeps the ids, so one dataset alone gives the same pairs and split as before.
void append_pairs(TransitionPairs& pairs, const TransitionPairs& more);

// The pairs of several datasets, in order, joined with append_pairs. Throws std::invalid_argument for
// no paths; opening a path that is not a dataset throws as Dataset::open.
TransitionPairs transition_pairs_from_datasets(const std::vector<std::string>& paths, const TransitionModelConfig& config,
                                               const std::function<void(std::size_t, std::size_t)>& on_progress = {});

// The augmentations the geometry allows, as mirror images of both windows of a pair. A parallel-jaw
// gripper is symmetric about both of its axes, so a grasp may be mirrored along x (columns), y (rows) or
// both (= a half turn); a shift along +x only along y, a shift along +y only along x (the motion must
// keep its direction). Window columns run along the gripper's x axis.
struct WindowFlip {
  bool columns = false;  // mirror x
  bool rows = false;     // mirror y
};
std::vector<WindowFlip> allowed_flips(Primitive primitive);
// In place on one square window of side size_px.
void flip_window(float* window, int size_px, WindowFlip flip);
// A uniformly chosen allowed flip.
WindowFlip random_flip(Primitive primitive, std::mt19937_64& rng);

}  // namespace pickahead

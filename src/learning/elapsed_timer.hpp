#pragma once
// A timer for the collection's time accounting (CollectTiming). Internal to src/learning.

#include <chrono>

namespace pickahead::collection {

// Adds the seconds of its lifetime to `total`.
struct AddElapsed {
  double& total;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  ~AddElapsed() { total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
};

}  // namespace pickahead::collection

#pragma once
// The training loop's vocabulary, shared by the loop (runner.hpp) and what it trains (the
// contrastive learners, the detector's task): where a step stands and what a loss returns.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <torch/torch.h>

namespace timclr::learn {

// Where training stands when a step runs: step counts from 0; total = steps of the whole run.
struct StepContext {
  std::int64_t step = 0, total_steps = 1;
  double progress() const { return total_steps > 0 ? static_cast<double>(step) / total_steps : 0.0; }
};

struct LossOutput {
  torch::Tensor loss;                                        // the scalar to back-propagate
  std::vector<std::pair<std::string, torch::Tensor>> terms;  // its named parts (detached)
};

}  // namespace timclr::learn

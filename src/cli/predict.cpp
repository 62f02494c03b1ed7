// pickahead predict: several actions ahead from one image, predicted vs. true images.

#include <cstdio>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/experiments/prediction_sequence.hpp"
#include "pickahead/image/png_io.hpp"

namespace pickahead::cli {

namespace {

struct PredictOptions {
  SceneOptions scene;
  std::string manipulation = "models/manipulation.pt", transition = "models/transition-bicycle.pt", out;
  PredictionSequenceConfig config;
  bool json = false;
};

int predict_command(const PredictOptions& o) {
  const auto robot = o.scene.robot_factory().make(o.scene.seed);
  PredictionSequenceConfig config = o.config;
  config.seed = o.scene.seed;
  const PredictionSequence sequence = predict_sequence(*robot, ManipulationModelHandle::load(o.manipulation),
                                                       TransitionModelHandle::load(o.transition), config);
  std::printf("%4s %2s %-10s %9s %8s %7s %10s %12s %14s\n", "step", "t", "primitive", "estimate", "sigma_a", "reward",
              "max sigma", "L1 predicted", "L1 first image");
  for (std::size_t k = 0; k < sequence.steps.size(); ++k) {
    const PredictionStep& s = sequence.steps[k];
    std::printf("%4zu %2d %-10s %9.3f %8.4f %7.0f %7.1f mm %9.2f mm %11.2f mm\n", k + 1, s.steps_since_image,
                std::string(to_string(s.action.primitive)).c_str(), s.estimated_reward, s.sigma_a, s.true_reward,
                1000 * s.max_sigma_m, s.l1_mm, s.l1_mm_nothing_changes);
  }
  if (!o.out.empty()) {
    write_rgb_png(o.out, sequence.picture());
    std::printf("wrote %s (rows: steps; columns: true image | predicted image | |error| 0-20 mm | sigma)\n", o.out.c_str());
  }
  if (o.json) std::cout << sequence.to_json().dump() << std::endl;
  return 0;
}

}  // namespace

void add_predict_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<PredictOptions>();
  o->config.policy.shifts = false;
  auto* cmd = app.add_subcommand("predict", "several actions ahead from one image: predicted vs true images");
  o->scene.add_to(*cmd, "mixed", 25);
  cmd->add_option("--model", o->manipulation, "manipulation model M")->check(CLI::ExistingFile)->capture_default_str();
  cmd->add_option("--transition", o->transition, "transition model T")->check(CLI::ExistingFile)->capture_default_str();
  cmd->add_option("--steps", o->config.steps, "actions after the one image")->check(CLI::Range(1, 100))->capture_default_str();
  cmd->add_option("--samples", o->config.samples, "N latent samples")->check(CLI::Range(2, 1000))->capture_default_str();
  cmd->add_option("--alpha", o->config.policy.lcb_alpha, "lower confidence bound psi - alpha sigma_a (eq. 8)")
      ->check(CLI::Range(0.0, 1000.0))->capture_default_str();
  cmd->add_option("--out", o->out, "PNG picture of the sequence");
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation&) { return predict_command(*o); }});
}

}  // namespace pickahead::cli

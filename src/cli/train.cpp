// pickahead train manipulation | transition: train M or T on a dataset.

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "command.hpp"
#include "options.hpp"
#include "train_follow.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/learning/data_parallel.hpp"
#include "pickahead/learning/manipulation_training.hpp"
#include "pickahead/learning/transition_training.hpp"

namespace pickahead::cli {

namespace {

// --world-size / --rank / --store, as `pickahead launch` adds them (docs/distributed-training.md).
void add_data_parallel_options(CLI::App& cmd, DataParallelConfig& parallel, int& micro_batches) {
  cmd.add_option("--world-size", parallel.world_size, "data parallel: number of ranks (processes)")
      ->check(CLI::Range(1, 65536))->capture_default_str();
  cmd.add_option("--rank", parallel.rank, "data parallel: this process's rank, 0 .. world size - 1 (0 writes the files)")
      ->capture_default_str();
  cmd.add_option("--store", parallel.store, "data parallel: tcp://HOST:PORT of rank 0 (rank 0 listens there)");
  cmd.add_option("--micro-batches", micro_batches,
                 "shards of each batch computed one after another (W here = W ranks' result)")
      ->check(CLI::Range(1, 4096))->capture_default_str();
}

// The process group of a data-parallel run, or none; connecting blocks until every rank has joined.
std::unique_ptr<ProcessGroup> join_process_group(const DataParallelConfig& parallel) {
  parallel.validate();
  if (!parallel.distributed()) return nullptr;
  std::fprintf(stderr, "rank %d of %d: joining %s ...\n", parallel.rank, parallel.world_size, parallel.store.c_str());
  auto group = std::make_unique<ProcessGroup>(parallel);
  std::fprintf(stderr, "rank %d of %d: all %d ranks joined\n", parallel.rank, parallel.world_size, parallel.world_size);
  return group;
}

struct TrainManipulationOptions {
  std::vector<std::string> dbs;
  std::string out, init, model_config, teacher, checkpoint;
  bool no_checkpoint = false;
  ManipulationTrainingConfig training;
  DataParallelConfig parallel;
  bool json = false;
};

int train_manipulation_command(const TrainManipulationOptions& o, const Invocation& invocation) {
  if (!o.init.empty() && !o.model_config.empty()) {
    throw ConfigError("train manipulation: --init " + o.init + " and --model-config " + o.model_config +
                      " both set the architecture; give one");
  }
  const ManipulationTrainingConfig& training = o.training;
  const std::unique_ptr<ProcessGroup> group = join_process_group(o.parallel);
  const bool writes_files = !group || group->writes_files();
  std::string sources;
  std::int64_t dataset_actions = 0;
  for (const auto& db : o.dbs) {
    sources += (sources.empty() ? "" : " + ") + db;
    dataset_actions += Dataset::open(db, OpenMode::read_only).action_count();
  }
  const ManipulationModelConfig config = o.model_config.empty()
                                             ? ManipulationModelConfig{}
                                             : ManipulationModelConfig::from_json(read_json_file(o.model_config));
  ManipulationModelHandle model =
      o.init.empty() ? ManipulationModelHandle::create(config, training.seed) : ManipulationModelHandle::load(o.init);
  std::fprintf(stderr, "loading training windows from %s ...\n", sources.c_str());
  const TrainingSet data = training_set_from_datasets(o.dbs, model.config());
  std::fprintf(stderr, "%zu windows; training (batch %d, Adam %.0e, at most %d epochs)\n", data.size(),
               training.batch_size, training.learning_rate, training.max_epochs);
  // At most: early stopping may end the training sooner.
  ProgressReporter epochs({"epochs at most", training.max_epochs, 0, false});
  const ManipulationModelHandle teacher =
      o.teacher.empty() ? ManipulationModelHandle{} : ManipulationModelHandle::load(o.teacher);
  if (!teacher.empty()) {
    std::fprintf(stderr, "distilling from %s (weight %.2f)\n", o.teacher.c_str(), training.distillation_weight);
  }
  ManipulationTrainingRun run;
  run.parallel = group.get();
  if (!o.no_checkpoint) run.checkpoint_path = o.checkpoint.empty() ? o.out + ".checkpoint" : o.checkpoint;
  const TrainingReport report = train_manipulation(model, data, training, [&](const EpochReport& e) {
    char detail[160];
    std::snprintf(detail, sizeof detail, "train loss %.4f  validation loss %.4f  accuracy %.1f %%  epoch %.1f s",
                  e.train_loss, e.validation_loss, 100 * e.validation_accuracy, e.seconds);
    epochs.update(e.epoch, detail);
  }, teacher, run);
  if (report.resumed) std::fprintf(stderr, "resumed from %s\n", run.checkpoint_path.c_str());
  if (!writes_files) {
    std::printf("rank %d: done (rank 0 writes %s)\n", group->rank(), o.out.c_str());
    return 0;
  }
  ModelMetadata metadata;
  metadata.config = model.config();
  metadata.dataset_id = sources;
  metadata.training_command = invocation.command_line;
  metadata.extra = {{"training", report.to_json()}, {"dataset_actions", dataset_actions}};
  if (!teacher.empty()) metadata.extra["teacher"] = o.teacher;
  model.save(o.out, metadata);
  // Finished: a new run of the same command starts afresh instead of resuming a finished run.
  if (!run.checkpoint_path.empty()) std::filesystem::remove(run.checkpoint_path);
  std::printf("wrote %s: best epoch %d, validation loss %.4f, accuracy %.1f %% (%zu train / %zu validation windows)\n",
              o.out.c_str(), report.best_epoch, report.best_validation_loss, 100 * report.best_validation_accuracy,
              report.train_samples, report.validation_samples);
  if (o.json) std::cout << report.to_json().dump() << std::endl;
  return 0;
}

struct TrainTransitionOptions {
  std::vector<std::string> dbs;
  std::string architecture = "bicycle", model_config, training_config;
  TransitionTrainingOutput output;
  TransitionTrainingConfig training;
  DataParallelConfig parallel;
  bool json = false;
  CLI::App* app = nullptr;  // to tell the options given on the command line
};

// The model and training settings: defaults, then the files, then the command line's options.
void resolve(const TrainTransitionOptions& o, TransitionModelConfig& model, TransitionTrainingConfig& training) {
  const std::string& init = o.output.init_model_path;
  if (!init.empty() && !o.model_config.empty()) {
    throw ConfigError("train transition: --init " + init + " and --model-config " + o.model_config +
                      " both set the architecture; give one");
  }
  if (!init.empty()) {
    model = read_transition_metadata(init).config;
    if (o.app->count("--model") && to_string(model.architecture) != o.architecture) {
      throw ConfigError("train transition: --init " + init + " is a " + to_string(model.architecture) + " model but --model " +
                        o.architecture);
    }
  }
  const auto architecture = init.empty() ? transition_architecture_from_string(o.architecture) : model.architecture;
  if (init.empty()) model = TransitionModelConfig::defaults(architecture);
  if (!o.model_config.empty()) {
    nlohmann::json json = read_json_file(o.model_config);
    if (json.is_object() && !json.contains("architecture")) json["architecture"] = o.architecture;
    model = TransitionModelConfig::from_json(json);
    if (model.architecture != architecture) {
      throw ConfigError(o.model_config + ": architecture " + to_string(model.architecture) + " but --model " +
                        o.architecture);
    }
  }
  training = o.training;
  if (o.training_config.empty()) return;
  TransitionTrainingConfig from_file;
  const nlohmann::json json = read_json_file(o.training_config);
  ConfigReader reader(json, "transition_training");
  from_file.read(reader);
  reader.reject_unknown_fields();
  if (o.app->count("--epochs")) from_file.epochs = o.training.epochs;
  if (o.app->count("--steps-per-epoch")) from_file.max_steps_per_epoch = o.training.max_steps_per_epoch;
  if (o.app->count("--batch")) from_file.batch_size = o.training.batch_size;
  if (o.app->count("--seed")) from_file.seed = o.training.seed;
  if (o.app->count("--successful-grasp-repeats")) from_file.successful_grasp_repeats = o.training.successful_grasp_repeats;
  if (o.app->count("--shift-repeats")) from_file.shift_repeats = o.training.shift_repeats;
  if (o.app->count("--micro-batches")) from_file.micro_batches = o.training.micro_batches;
  training = from_file;
}

int train_transition_command(const TrainTransitionOptions& o, const Invocation& invocation) {
  TransitionModelConfig model;
  TransitionTrainingConfig training;
  resolve(o, model, training);
  const std::unique_ptr<ProcessGroup> group = join_process_group(o.parallel);
  TransitionTrainingOutput output = o.output;
  if (output.grid_directory.empty()) output.grid_directory = output.model_path + "-grids";
  std::string sources;
  for (const auto& db : o.dbs) sources += (sources.empty() ? "" : " + ") + db;
  output.provenance.dataset_id = sources;
  output.provenance.training_command = invocation.command_line;

  const bool tty = stderr_is_terminal();
  std::fprintf(stderr, "loading window pairs from %s ...\n", sources.c_str());
  ProgressReporter loading({"actions", 0, 0, tty});
  const TransitionPairs pairs = transition_pairs_from_datasets(o.dbs, model, [&](std::size_t done, std::size_t total) {
    if (!tty) return;
    loading.set_total(static_cast<long long>(total));
    loading.update(static_cast<long long>(done));
  });
  loading.finish();
  std::fprintf(stderr, "%zu pairs; training %s (batch %d, %d epochs%s%s), checkpoint %s.checkpoint\n",
               pairs.size(), to_string(model.architecture).c_str(), training.batch_size, training.epochs,
               output.init_model_path.empty() ? "" : ", from ", output.init_model_path.c_str(), output.model_path.c_str());
  TransitionTrainingReport report;
  ProgressReporter steps({"steps", 0, 0, tty});
  train_transition(
      pairs, model, training, output, &report,
      [&](const TransitionTrainingProgress& p) {
        if (group && !group->writes_files()) return;  // rank 0 reports for all
        if (tty || p.step % 50 == 0 || p.step == p.total_steps) {
          char detail[96];
          std::snprintf(detail, sizeof detail, "epoch %d/%d  G %.3f  D %.3f", p.epoch, p.epochs, p.generator_loss,
                        p.discriminator_loss);
          steps.show(p.progress, detail);
        }
      },
      [&](const TransitionEpochReport& e) {
        char line[256];
        std::snprintf(line, sizeof line, "epoch %3d  G %.3f  D %.3f  L1 %.4f  KL %.3f  validation L1 %.2f mm (window) "
                      "%.2f mm (changed; nothing-changes %.2f mm)  %.0f s", e.epoch, e.generator_loss,
                      e.discriminator_loss, e.l1, e.kl, e.validation_l1_mm_window, e.validation_l1_mm_changed,
                      e.validation_l1_mm_unchanged_baseline, e.seconds);
        steps.message(line);
      },
      group.get());
  if (group && !group->writes_files()) {
    std::printf("rank %d: done (rank 0 writes %s)\n", group->rank(), output.model_path.c_str());
    return 0;
  }
  std::printf("wrote %s (%zu train / %zu validation pairs%s)\n", output.model_path.c_str(), report.train_pairs,
              report.validation_pairs, report.resumed ? ", resumed from its checkpoint" : "");
  if (o.json) std::cout << report.to_json().dump() << std::endl;
  return 0;
}

void add_train_manipulation(CLI::App& train, Commands& commands) {
  auto o = std::make_shared<TrainManipulationOptions>();
  auto* cmd = train.add_subcommand("manipulation", "train the manipulation model M");
  cmd->add_option("--db", o->dbs, "datasets, SQLite files or postgresql://... (several: their windows together, "
                                 "episodes kept apart)")
      ->required()->check(existing_dataset());
  cmd->add_option("--out", o->out, "model file to write (required, but with --follow)");
  auto follow = std::make_shared<FollowOptions>();
  add_follow_options(*cmd, *follow);
  cmd->add_option("--init", o->init, "start from this model (warm start)")->check(CLI::ExistingFile);
  cmd->add_option("--teacher", o->teacher, "distil from this model (soft targets on all outputs)")->check(CLI::ExistingFile);
  cmd->add_option("--distillation-weight", o->training.distillation_weight,
                  "share of the loss on the teacher's outputs (with --teacher)")
      ->check(field_range(ManipulationTrainingConfig::schema(), "distillation_weight"))->capture_default_str();
  cmd->add_option("--model-config", o->model_config, "JSON file with the architecture of M (widths), without --init")
      ->check(CLI::ExistingFile);
  const auto& m = ManipulationTrainingConfig::schema();
  cmd->add_option("--epochs", o->training.max_epochs, "at most this many epochs")->check(field_range(m, "max_epochs"))->capture_default_str();
  cmd->add_option("--patience", o->training.patience, "early stopping patience")->check(field_range(m, "patience"))->capture_default_str();
  cmd->add_option("--batch", o->training.batch_size, "batch size")->check(field_range(m, "batch_size"))->capture_default_str();
  cmd->add_option("--lr", o->training.learning_rate, "Adam learning rate")->check(field_range(m, "learning_rate"))->capture_default_str();
  cmd->add_option("--steps-per-epoch", o->training.max_steps_per_epoch, "cap per epoch (0: full pass)")
      ->check(field_range(m, "max_steps_per_epoch"))->capture_default_str();
  cmd->add_option("--seed", o->training.seed, "seed")->capture_default_str();
  cmd->add_option("--checkpoint", o->checkpoint,
                  "written after every epoch and resumed from when present; removed when done (default: OUT.checkpoint)");
  cmd->add_flag("--no-checkpoint", o->no_checkpoint, "no checkpoint");
  add_data_parallel_options(*cmd, o->parallel, o->training.micro_batches);
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o, follow](const Invocation& i) {
                        if (follow->enabled) {
                          return train_follow_command(*follow, o->dbs, o->out, o->model_config, o->training, o->json, i);
                        }
                        if (o->out.empty()) throw CLI::RequiredError("--out");
                        return train_manipulation_command(*o, i);
                      }});
}

void add_train_transition(CLI::App& train, Commands& commands) {
  auto o = std::make_shared<TrainTransitionOptions>();
  auto* cmd = train.add_subcommand("transition", "train the transition model T (BicycleGAN, Pix2Pix or VAE)");
  o->app = cmd;
  cmd->add_option("--model", o->architecture, "architecture")
      ->check(CLI::IsMember({"bicycle", "pix2pix", "vae"}))->capture_default_str();
  cmd->add_option("--db", o->dbs, "datasets, SQLite files or postgresql://... (several: their pairs together, "
                                 "episodes kept apart)")
      ->required()->check(existing_dataset());
  cmd->add_option("--out", o->output.model_path, "model file to write (resumes OUT.checkpoint if present)")->required();
  cmd->add_option("--init", o->output.init_model_path,
                  "fine-tune: start from this model's networks (discriminators and encoder included); its config is used")
      ->check(CLI::ExistingFile);
  cmd->add_option("--grids", o->output.grid_directory, "folder for a picture grid per epoch (default: OUT-grids)");
  cmd->add_option("--model-config", o->model_config, "JSON file with the network's widths (see docs/config.md)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--training-config", o->training_config, "JSON file with training settings")->check(CLI::ExistingFile);
  const auto& t = TransitionTrainingConfig::schema();
  cmd->add_option("--epochs", o->training.epochs, "epochs")->check(field_range(t, "epochs"))->capture_default_str();
  cmd->add_option("--steps-per-epoch", o->training.max_steps_per_epoch, "cap per epoch (0: full pass)")
      ->check(field_range(t, "max_steps_per_epoch"))->capture_default_str();
  cmd->add_option("--batch", o->training.batch_size, "batch size")->check(field_range(t, "batch_size"))->capture_default_str();
  cmd->add_option("--successful-grasp-repeats", o->training.successful_grasp_repeats,
                  "each successful grasp this many times per epoch")
      ->check(field_range(t, "successful_grasp_repeats"))->capture_default_str();
  cmd->add_option("--shift-repeats", o->training.shift_repeats, "each shift this many times per epoch")
      ->check(field_range(t, "shift_repeats"))->capture_default_str();
  cmd->add_option("--seed", o->training.seed, "seed")->capture_default_str();
  add_data_parallel_options(*cmd, o->parallel, o->training.micro_batches);
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation& i) { return train_transition_command(*o, i); }});
}

}  // namespace

void add_train_commands(CLI::App& app, Commands& commands) {
  auto* train = app.add_subcommand("train", "train a model on a dataset");
  train->require_subcommand(1);
  add_train_manipulation(*train, commands);
  add_train_transition(*train, commands);
}

}  // namespace pickahead::cli

#pragma once
// Internal to src/models: the file format shared by saved models. A file is a torch::serialize archive
// holding the module's parameters and buffers plus two string entries, "pickahead_format" (e.g.
// "pickahead.transition_model v1") and "pickahead_metadata" (JSON, a SavedModelMetadata).

#include <torch/serialize/archive.h>
#include <torch/nn/module.h>

#include <stdexcept>
#include <string>

#include "pickahead/core/config.hpp"
#include "pickahead/models/model_metadata.hpp"

namespace pickahead::model_archive {

// A kind of model file: its format tag and its name in errors ("transition model").
struct Format {
  const char* tag;
  const char* kind;
};

std::string utc_now_iso8601();
std::string first_line(const std::string& text);

// Writes atomically (core/atomic_file.hpp): a killed process never leaves a half-written file.
void save(const torch::nn::Module& module, const Format& format, const std::string& metadata_json,
          const std::string& path);

// Loads the archive, checks the format tag and returns the metadata JSON text. Throws std::runtime_error
// naming the path: no such file, not a LibTorch archive, another format (named), no metadata.
std::string open(torch::serialize::InputArchive& archive, const std::string& path, const Format& format);

// module.load(archive) with errors that name the path.
void load_parameters(torch::nn::Module& module, torch::serialize::InputArchive& archive, const std::string& path,
                     const Format& format);

// ---- typed on the module holder (e.g. ManipulationModel, whose ->config() is its config) ----

template <typename Metadata>
Metadata open_with_metadata(torch::serialize::InputArchive& archive, const std::string& path, const Format& format) {
  const std::string text = open(archive, path, format);
  return Metadata::from_json(parse_json(text, path + " (metadata)"), path);
}

// metadata.config must be the model's config; created_at is filled in when empty.
template <typename Holder, typename Metadata>
void save_model(const Holder& model, Metadata metadata, const std::string& path, const Format& format) {
  const auto differences = config_differences(model->config(), metadata.config);
  if (!differences.empty()) {
    throw std::runtime_error(path + ": metadata config is not the model's config: " + join_differences(differences));
  }
  if (metadata.created_at.empty()) metadata.created_at = utc_now_iso8601();
  save(*model, format, metadata.to_json().dump(), path);
}

// A model built from the file's own config, in eval mode.
template <typename Holder, typename Metadata>
Holder load_model(const std::string& path, const Format& format, Metadata* metadata) {
  torch::serialize::InputArchive archive;
  const auto stored = open_with_metadata<Metadata>(archive, path, format);
  Holder model(stored.config);
  load_parameters(*model, archive, path, format);
  model->eval();
  if (metadata != nullptr) *metadata = stored;
  return model;
}

// Into an existing model, whose config the file's must equal (else the differing fields are named).
template <typename Holder, typename Metadata>
void load_model_into(Holder& model, const std::string& path, const Format& format, Metadata* metadata) {
  torch::serialize::InputArchive archive;
  const auto stored = open_with_metadata<Metadata>(archive, path, format);
  const auto differences = config_differences(model->config(), stored.config);
  if (!differences.empty()) {
    throw std::runtime_error(path + ": " + format.kind + " config does not match: " + join_differences(differences));
  }
  load_parameters(*model, archive, path, format);
  if (metadata != nullptr) *metadata = stored;
}

template <typename Metadata>
Metadata read_metadata(const std::string& path, const Format& format) {
  torch::serialize::InputArchive archive;
  return open_with_metadata<Metadata>(archive, path, format);
}

}  // namespace pickahead::model_archive

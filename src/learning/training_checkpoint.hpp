#pragma once
// The file format shared by M's and T's training checkpoints: a torch archive with the tensors of a
// run and a JSON "state" entry that names the format and the run it belongs to ("identity": configs,
// data, shards). Internal to src/learning (includes LibTorch).

#include <torch/torch.h>

#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "pickahead/core/atomic_file.hpp"
#include "pickahead/core/config.hpp"

namespace pickahead {

struct CheckpointKind {
  const char* format;         // the "format" value, e.g. "pickahead.manipulation_checkpoint v1"
  const char* name;           // for messages, e.g. "manipulation training"
  const char* what_differs;   // for messages, e.g. "config, data or shards"
  const char* how_to_restart; // for messages, e.g. "delete it to start over"
};

// Adds `state` (with format and identity) to `archive` and writes it atomically over `path`
// (core/atomic_file.hpp): a run killed while writing leaves the previous checkpoint intact.
inline void write_training_checkpoint(torch::serialize::OutputArchive& archive, const CheckpointKind& kind,
                                      const nlohmann::json& identity, nlohmann::json state, const std::string& path) {
  state["format"] = kind.format;
  state["identity"] = identity;
  archive.write("state", c10::IValue(state.dump()));
  std::ostringstream bytes;
  archive.save_to(bytes);
  write_file_atomically(path, bytes.str());
}

// Loads the checkpoint at `path` into `archive` and returns its state; false when there is no file.
// Throws std::runtime_error naming the path when it is damaged, of another format or of another run.
inline bool read_training_checkpoint(const std::string& path, const CheckpointKind& kind, const nlohmann::json& identity,
                                     torch::serialize::InputArchive& archive, nlohmann::json& state) {
  if (!std::filesystem::is_regular_file(path)) return false;
  c10::IValue state_text;
  try {
    archive.load_from(path);
    if (!archive.try_read("state", state_text) || !state_text.isString()) throw std::runtime_error("no state entry");
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": damaged " + kind.name + " checkpoint (" + std::string(e.what()).substr(0, 200) +
                             "); " + kind.how_to_restart);
  }
  state = parse_json(state_text.toStringRef(), path);
  if (state.value("format", "") != kind.format) {
    throw std::runtime_error(path + ": not a " + kind.name + " checkpoint");
  }
  if (state.at("identity") != identity) {
    throw std::runtime_error(path + ": the checkpoint is of another training run (" + kind.what_differs +
                             " differ): " + state.at("identity").dump() + " vs " + identity.dump() + "; " +
                             kind.how_to_restart);
  }
  return true;
}

}  // namespace pickahead

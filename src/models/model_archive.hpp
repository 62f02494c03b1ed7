#pragma once
// Internal to src/models: the file format shared by saved models. A file is a torch::serialize archive
// holding the module's parameters and buffers plus two string entries, "pickahead_format" (e.g.
// "pickahead.transition_model v1") and "pickahead_metadata" (JSON).

#include <torch/serialize/archive.h>
#include <torch/nn/module.h>

#include <string>

namespace pickahead::model_archive {

std::string utc_now_iso8601();
std::string first_line(const std::string& text);

// Writes next to `path` and renames, so that a killed process never leaves a half-written file.
// `kind` ("transition model") names the file's kind in errors.
void save(const torch::nn::Module& module, const std::string& format_tag, const std::string& metadata_json,
          const std::string& path, const std::string& kind);

// Loads the archive, checks the format tag and returns the metadata JSON text. Throws std::runtime_error
// naming the path: no such file, not a LibTorch archive, another format (named), no metadata.
std::string open(torch::serialize::InputArchive& archive, const std::string& path, const std::string& format_tag,
                 const std::string& kind);

// module.load(archive) with errors that name the path.
void load_parameters(torch::nn::Module& module, torch::serialize::InputArchive& archive, const std::string& path,
                     const std::string& kind);

}  // namespace pickahead::model_archive

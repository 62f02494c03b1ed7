#include "pickahead/learning/published_models.hpp"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace pickahead {

namespace {

namespace fs = std::filesystem;

// A file of its own in the temporary directory, removed when the object goes (checkpoints are written
// and read through files: that is the format ManipulationModelHandle knows).
class TemporaryFile {
 public:
  TemporaryFile() {
    static std::atomic<int> counter{0};
    path_ = fs::temp_directory_path() /
            ("pickahead-model-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".pt");
  }
  ~TemporaryFile() {
    std::error_code ignored;
    fs::remove(path_, ignored);
  }
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  std::string path() const { return path_.string(); }

 private:
  fs::path path_;
};

}  // namespace

std::int64_t publish_manipulation_model(Dataset& dataset, const ManipulationModelHandle& model,
                                        const ModelMetadata& metadata, std::int64_t trained_on_actions) {
  const TemporaryFile file;
  model.save(file.path(), metadata);
  std::ifstream in(file.path(), std::ios::binary);
  const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (bytes.empty()) throw std::runtime_error("publish_manipulation_model: the checkpoint " + file.path() + " is empty");
  return dataset.publish_model(published_manipulation_model_name, trained_on_actions,
                               {{"config", model.config().to_json()}}, bytes);
}

ManipulationModelHandle load_published_manipulation_model(const Dataset& dataset, const PublishedModel& published) {
  const std::vector<std::uint8_t> bytes = dataset.model_bytes(published.id);
  const TemporaryFile file;
  {
    std::ofstream out(file.path(), std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + file.path() + " (model " + std::to_string(published.id) + ")");
  }
  try {
    return ManipulationModelHandle::load(file.path());
  } catch (const std::exception& error) {
    throw std::runtime_error("dataset '" + dataset.path() + "': published model " + std::to_string(published.id) +
                             " does not load: " + error.what());
  }
}

}  // namespace pickahead

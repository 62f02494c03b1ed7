#include "pickahead/core/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>

namespace pickahead {

namespace {

constexpr std::string_view temporary_infix = ".tmp.";

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what, int error) {
  throw std::runtime_error(path.string() + ": cannot write (" + what + ": " + std::strerror(error) + ")");
}

// Flushes the folder's entry of the renamed file too (best effort: not every file system allows it).
void sync_folder(const std::filesystem::path& folder) {
  const int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
  const std::filesystem::path folder = path.parent_path();
  if (!folder.empty()) {
    std::error_code error;
    std::filesystem::create_directories(folder, error);
    if (error) fail(path, "creating " + folder.string(), error.value());
  }
  std::string temporary = path.string() + std::string(temporary_infix) + "XXXXXX";
  const int fd = ::mkstemp(temporary.data());
  if (fd < 0) fail(path, "creating a temporary file", errno);
  const auto give_up = [&](const char* what) {
    const int error = errno;
    ::close(fd);
    ::unlink(temporary.c_str());
    fail(path, what, error);
  };
  for (std::size_t written = 0; written < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      give_up("writing");
    }
    written += static_cast<std::size_t>(n);
  }
  // mkstemp makes the file 0600; results are for others to read too. (Not 0666 less the umask: asking
  // for the umask changes it for a moment, which other threads would see.)
  if (::fchmod(fd, 0644) != 0) give_up("setting its mode");
  if (::fsync(fd) != 0) give_up("flushing");
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(temporary.c_str());
    fail(path, "closing", error);
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(temporary.c_str());
    fail(path, "renaming " + temporary, error);
  }
  sync_folder(folder);
}

bool is_temporary_of(const std::filesystem::path& file, const std::filesystem::path& path) {
  if (file.parent_path() != path.parent_path()) return false;
  const std::string name = file.filename().string(), prefix = path.filename().string() + std::string(temporary_infix);
  return name.size() == prefix.size() + 6 && name.starts_with(prefix);
}

}  // namespace pickahead

#pragma once
// Files that are never half-written: the bytes go to a temporary file in the same folder, are flushed to
// the disk (fsync) and the temporary is renamed over the file, so that a process killed at any moment
// (or a power loss) leaves the old file or the new one. LibTorch-free.

#include <filesystem>
#include <string_view>

namespace pickahead {

// Writes `bytes` to `path` atomically as above (its folder created when missing). Throws
// std::runtime_error naming the path when it cannot; the file at `path` is then as it was.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

// True for the temporary files write_file_atomically makes for `path` ("NAME.tmp.XXXXXX" beside it). A
// killed write leaves one behind; readers of `path` never see it.
bool is_temporary_of(const std::filesystem::path& file, const std::filesystem::path& path);

}  // namespace pickahead

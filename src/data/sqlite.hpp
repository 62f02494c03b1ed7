#pragma once
// The SQLite driver of the dataset (sql.hpp) over SQLite's C API. Internal to src/data.
//
// One file in WAL mode (synchronous = NORMAL: a commit survives a killed process, only a power loss may
// undo the last ones). Write transactions begin IMMEDIATE, taking the write lock up front: a deferred
// transaction that reads first and then writes can fail with SQLITE_BUSY half way when another process
// writes, which the busy timeout cannot fix.

#include <memory>
#include <string>

#include "sql.hpp"

namespace pickahead::sqlite {

// Throws std::runtime_error naming the path: a missing file (read_only), a file SQLite cannot open.
std::unique_ptr<sql::Connection> open_connection(const std::string& path, bool read_only);

}  // namespace pickahead::sqlite

#pragma once
// The PostgreSQL driver of the dataset (sql.hpp) over libpq. Internal to src/data.
//
// Many collectors may write into one database at once: every write is one transaction, ids come from
// the server's identity sequences, and readers see only committed rows (MVCC), so a killed writer
// loses at most its transaction in flight. Parameters are sent and results received in binary, so
// numbers round-trip exactly and bytes need no escaping.

#include <memory>
#include <string>

#include "sql.hpp"

namespace pickahead::postgres {

// uri: a libpq connection URI (postgresql://user@host:port/database?...); what it leaves out comes
// from the PG* environment variables, as for psql. `display`: how errors name it (no password).
// Throws std::runtime_error naming `display` and the server's message when the connection fails.
std::unique_ptr<sql::Connection> open_connection(const std::string& uri, const std::string& display);

}  // namespace pickahead::postgres

#pragma once
// Where a result came from: the commit of the source tree the binary was built from, the machine and
// the time. Experiments store it in their result.json, the report shows it.

#include <nlohmann/json.hpp>

namespace pickahead {

// {"commit", "machine": {"cpu", "cores", "os"}, "time_utc"}. The commit is `git describe --always --dirty`
// of the source tree named at build time ("unknown" without git or outside a clone); the other fields are
// "unknown" where the system does not say.
nlohmann::json provenance();

}  // namespace pickahead

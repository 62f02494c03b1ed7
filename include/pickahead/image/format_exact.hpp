#pragma once
// Text for numbers that other programs read back: PNG metadata, CSV exports.

#include <string>

namespace pickahead {

// Shortest text that reads back as exactly the same double, independent of the locale (a CSV reader in
// a German locale would otherwise see "0,5").
std::string format_exact(double value);

}  // namespace pickahead

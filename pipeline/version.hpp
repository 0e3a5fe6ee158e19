// Pulmo's version and the git commit it was built from (generated at build time).
#pragma once
#include <string>

namespace pulmo {
std::string version();     // "0.1.0"
std::string git_commit();  // short hash, with "-dirty" for uncommitted changes, or "unknown"
}  // namespace pulmo

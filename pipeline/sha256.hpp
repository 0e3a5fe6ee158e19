// SHA-256 of a file or a string (FIPS 180-4), for the provenance of every output.
#pragma once
#include <string>

namespace pulmo {
std::string sha256_hex(const std::string& data);
std::string sha256_of_file(const std::string& path);  // InputError if unreadable
}  // namespace pulmo

// A check of an OpenEXR file's header before the OpenEXR library reads it. OpenEXR 3.1 (the
// Debian 12 library under OpenImageIO) allocates the size an attribute claims before it
// reads the attribute: a 100-byte file claiming a 2 GB string attribute costs 2 GB. Here
// every attribute's size is checked against the bytes the file has, without allocating.
#pragma once

#include <cstdint>
#include <string>

namespace caustic {

// The first bytes of an OpenEXR file (`head`, at most the whole file) and the file's size.
// Returns "" when every header (one, or several for a multi-part file) is well formed: each
// attribute a NUL-terminated name and type, a size in [0, the bytes left in the file], all
// within `head`; otherwise what is wrong, for an error message.
std::string exrHeaderProblem(const std::string& head, std::uint64_t fileBytes);

}  // namespace caustic

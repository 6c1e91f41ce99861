// Reading JSON that users hand us: scene, surface and design-folder files, checkpoints, and
// the text the Python module passes on. Hostile input ends in an InputError, never in a
// crash or an unbounded allocation:
//  - a file must be a regular file (a FIFO, a device or a folder is refused before anything
//    is read from it) of at most kMaxJsonBytes;
//  - nesting at most kMaxJsonDepth levels: the JSON library copies and prints values
//    recursively, so 10^5 nested brackets would overflow the stack (the formats need 5);
//  - every key at most once per object (the library would keep the last one silently);
//  - numbers beyond the range of a double are refused ("number overflow").
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

namespace caustic {

inline constexpr std::size_t kMaxJsonBytes = std::size_t(64) << 20;  // a 1024 x 1024 surface
                                                                     // file is about 26 MB
inline constexpr int kMaxJsonDepth = 64;

// The file's JSON. InputError(path, pointer, ...) for a missing, unreadable, oversized,
// malformed, too deep or duplicate-keyed file; the pointer names a duplicate key.
nlohmann::json readJsonFile(const std::string& path);

// The same checks for text that claims to come from `file` (may be empty).
nlohmann::json parseJsonText(const std::string& text, const std::string& file);

}  // namespace caustic

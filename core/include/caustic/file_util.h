// Writing files so that a failure loses nothing: the content goes to a temporary file in
// the destination's folder, which is renamed over the destination only when complete.
#pragma once

#include <functional>
#include <string>

namespace caustic {

// Writes `content` to `path` atomically. Raises InputError (file = path) when the folder
// does not exist or cannot be written.
void writeFileAtomic(const std::string& path, const std::string& content);

// Runs write(tmpPath) for a writer that insists on producing the file itself (OpenImageIO,
// OpenCASCADE), then renames tmpPath over path. tmpPath keeps path's extension so that
// format detection by extension still works. On any exception the temporary is removed.
void writeViaTemporary(const std::string& path,
                       const std::function<void(const std::string& tmpPath)>& write);

// Raises InputError unless `path` could be created or replaced (its folder exists and is
// writable, and it is not a folder). Used to fail before long computations.
void checkWritable(const std::string& path);

// Creates the folder (and parents) or raises InputError.
void ensureDirectory(const std::string& path);

}  // namespace caustic

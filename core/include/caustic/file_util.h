// Writing files so that a failure loses nothing: the content goes to a temporary file in
// the destination's folder, which is renamed over the destination only when complete.
#pragma once

#include <cstddef>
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

// The bytes of the file at `path`, which must be a regular file of at most maxBytes bytes.
// A folder, a FIFO or a device is refused before anything is read from it (a read that
// could block or never end); a file that grows while it is read is cut off at maxBytes + 1
// and refused. InputError(path, "", ...) names `what` ("a JSON file") as the expectation.
std::string readRegularFile(const std::string& path, std::size_t maxBytes, const std::string& what);

// The first (at most) n bytes of the regular file at `path`, with readRegularFile's checks
// on the kind of file.
std::string readFileHead(const std::string& path, std::size_t n, const std::string& what);

// Raises InputError(folder, "", ...) unless `folder` is a writable folder or could be made:
// its parent folder exists and is writable, or with `parentsToo` the nearest folder above it
// that exists is writable. Creates nothing: a command checks its output folder before it
// starts and makes it (ensureDirectory) only when it writes.
void checkFolderWritable(const std::string& folder, bool parentsToo = false);

// Creates the folder (and parents) or raises InputError.
void ensureDirectory(const std::string& path);

}  // namespace caustic

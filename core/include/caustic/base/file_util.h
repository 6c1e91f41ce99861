// Writing files so that a failure loses nothing: the content goes to a temporary file in
// the destination's folder, which is renamed over the destination only when complete.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace caustic {

// Writes `content` to `path` atomically, making its missing folders first (as mkdir -p).
// Raises InputError (file = path) when its folder cannot be made or written.
void writeFileAtomic(const std::string& path, const std::string& content);

// Runs write(tmpPath) for a writer that insists on producing the file itself (OpenImageIO,
// OpenCASCADE), then renames tmpPath over path; path's missing folders are made first. tmpPath
// keeps path's extension so that format detection by extension still works. On any exception the
// temporary is removed.
void writeViaTemporary(const std::string& path,
                       const std::function<void(const std::string& tmpPath)>& write);

// Raises InputError unless `path` could be created or replaced: it is not a folder, and its
// folder, or the nearest folder above it that exists, is a writable folder (the missing ones
// are made when the file is written, as mkdir -p would). Creates nothing. Used to fail
// before long computations.
void checkWritable(const std::string& path);

// The bytes of the file at `path`, which must be a regular file of at most maxBytes bytes.
// A folder, a FIFO or a device is refused before anything is read from it (a read that
// could block or never end); a file that grows while it is read is cut off at maxBytes + 1
// and refused. InputError(path, "", ...) names `what` ("a JSON file") as the expectation.
std::string readRegularFile(const std::string& path, std::size_t maxBytes, const std::string& what);

// The first (at most) n bytes of the regular file at `path`, with readRegularFile's checks
// on the kind of file.
std::string readFileHead(const std::string& path, std::size_t n, const std::string& what);

// Raises InputError(folder, "", ...) unless `folder` is a writable folder or could be made
// with its missing parents (mkdir -p): the nearest folder above it that exists is a writable
// folder; a relative path's last parent is the working folder. Creates nothing: a command
// checks its output folder before it starts and makes it (ensureDirectory) only when it
// writes.
void checkFolderWritable(const std::string& folder);

// Creates the folder (and parents) or raises InputError.
void ensureDirectory(const std::string& path);

}  // namespace caustic

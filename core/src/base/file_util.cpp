#include "caustic/base/file_util.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "caustic/base/error.h"

namespace caustic {

namespace fs = std::filesystem;

namespace {

std::string temporaryNameFor(const std::string& path) {
    const fs::path p(path);
    std::random_device rd;
    const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(rd() & 0xFFFFFF);
    // ".name.tag.tmp.ext": hidden, and the extension survives for writers that dispatch on it.
    return (p.parent_path() /
            ("." + p.stem().string() + "." + tag + ".tmp" + p.extension().string()))
        .string();
}

}  // namespace

namespace {

// The nearest folder at or above `p` that exists: `p` itself, else its parents, as
// `mkdir -p` would meet them. A relative path's last parent is the working folder ("out"'s
// parent is "", which is "."), not "does not exist".
fs::path nearestExisting(fs::path p) {
    std::error_code ec;
    if (p.empty()) return ".";
    while (!fs::exists(p, ec)) {
        const fs::path up = p.parent_path();
        if (up.empty()) return ".";
        if (up == p) break;  // a root that does not exist
        p = up;
    }
    return p;
}

// Raises InputError(what, "", prefix + ...) unless `dir`, or the nearest folder above it
// that exists, is a writable folder (so that `dir` is or can be made).
void checkCanMakeFolder(const fs::path& dir, const std::string& what, const std::string& prefix) {
    std::error_code ec;
    const fs::path existing = nearestExisting(dir);
    if (!fs::is_directory(existing, ec))
        throw InputError(what, "",
                         prefix + existing.string() +
                             (fs::exists(existing, ec) ? " is not a folder" : " does not exist"));
    if (::access(existing.c_str(), W_OK) != 0)
        throw InputError(what, "", prefix + existing.string() + " is not writable");
}

}  // namespace

void checkWritable(const std::string& path) {
    const fs::path p(path);
    std::error_code ec;
    if (fs::is_directory(p, ec)) throw InputError(path, "", "expected a file path, got a folder");
    checkCanMakeFolder(p.parent_path(), path, "cannot write: the folder ");
    if (fs::exists(p, ec) && ::access(p.c_str(), W_OK) != 0)
        throw InputError(path, "", "cannot write: the file is not writable");
}

void writeViaTemporary(const std::string& path,
                       const std::function<void(const std::string& tmpPath)>& write) {
    checkWritable(path);
    const fs::path parent = fs::path(path).parent_path();
    if (!parent.empty()) ensureDirectory(parent.string());  // as mkdir -p would
    const std::string tmp = temporaryNameFor(path);
    try {
        write(tmp);
    } catch (...) {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw;
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw InputError(path, "", "cannot write: rename failed (" + ec.message() + ")");
    }
}

void writeFileAtomic(const std::string& path, const std::string& content) {
    writeViaTemporary(path, [&](const std::string& tmp) {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) throw InputError(path, "", std::string("cannot write: ") + std::strerror(errno));
        out.write(content.data(), static_cast<std::streamsize>(content.size()));
        out.flush();
        if (!out) throw InputError(path, "", "cannot write: the disk may be full");
    });
}

namespace {

// An open regular file; InputError for anything else (regularFile's contract).
class RegularFile {
  public:
    RegularFile(const std::string& path, const std::string& what) : path_(path) {
        // O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then refuses it.
        fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
        if (fd_ < 0) {
            const int e = errno;
            if (e == ENOENT) throw InputError(path, "", "expected " + what + ", found nothing");
            throw InputError(path, "",
                             std::string("cannot open the file: ") + std::strerror(e) +
                                 " (expected " + what + ")");
        }
        struct stat st {};
        if (::fstat(fd_, &st) != 0) fail();
        if (S_ISDIR(st.st_mode)) throw InputError(path, "", "expected " + what + ", got a folder");
        if (!S_ISREG(st.st_mode))
            throw InputError(
                path, "", "expected " + what + ", got a special file (a pipe, socket or device)");
        size_ = std::uint64_t(st.st_size);
    }
    ~RegularFile() { ::close(fd_); }
    RegularFile(const RegularFile&) = delete;
    RegularFile& operator=(const RegularFile&) = delete;

    std::uint64_t size() const { return size_; }

    // Up to n bytes from the start (fewer at the end of the file).
    std::string read(std::size_t n) {
        std::string bytes;
        bytes.resize(std::min<std::uint64_t>(size_ + 1, n));
        std::size_t have = 0;
        while (have < n) {
            if (have == bytes.size()) bytes.resize(std::min(n, 2 * bytes.size()));
            const ssize_t got = ::read(fd_, bytes.data() + have, bytes.size() - have);
            if (got < 0 && errno == EINTR) continue;
            if (got < 0) fail();
            if (got == 0) break;
            have += std::size_t(got);
        }
        bytes.resize(have);
        return bytes;
    }

  private:
    [[noreturn]] void fail() const {
        throw InputError(path_, "", std::string("cannot read the file: ") + std::strerror(errno));
    }
    std::string path_;
    int fd_ = -1;
    std::uint64_t size_ = 0;
};

}  // namespace

std::string readRegularFile(const std::string& path, std::size_t maxBytes,
                            const std::string& what) {
    RegularFile f(path, what);
    auto tooLarge = [&] {
        return InputError(path, "",
                          "expected " + what + " of at most " + std::to_string(maxBytes >> 20) +
                              " MiB, got a larger one");
    };
    if (f.size() > maxBytes) throw tooLarge();
    // One byte more than allowed: a file that grew since fstat is caught, not read forever.
    std::string bytes = f.read(maxBytes + 1);
    if (bytes.size() > maxBytes) throw tooLarge();
    return bytes;
}

std::string readFileHead(const std::string& path, std::size_t n, const std::string& what) {
    return RegularFile(path, what).read(n);
}

void checkFolderWritable(const std::string& folder) {
    const fs::path p(folder);
    std::error_code ec;
    if (fs::exists(p, ec)) {
        if (!fs::is_directory(p, ec)) throw InputError(folder, "", "expected a folder, got a file");
        if (::access(p.c_str(), W_OK) != 0)
            throw InputError(folder, "", "cannot write: the folder is not writable");
        return;
    }
    checkCanMakeFolder(p.parent_path(), folder, "cannot create the folder: ");
}

void ensureDirectory(const std::string& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        if (::access(path.c_str(), W_OK) != 0)
            throw InputError(path, "", "cannot write: the folder is not writable");
        return;
    }
    if (fs::exists(path, ec)) throw InputError(path, "", "expected a folder, got a file");
    fs::create_directories(path, ec);
    if (ec) throw InputError(path, "", "cannot create the folder (" + ec.message() + ")");
}

}  // namespace caustic

#include "caustic/file_util.h"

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

#include "caustic/error.h"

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

void checkWritable(const std::string& path) {
    const fs::path p(path);
    std::error_code ec;
    if (fs::is_directory(p, ec)) throw InputError(path, "", "expected a file path, got a folder");
    const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
    if (!fs::is_directory(dir, ec))
        throw InputError(path, "", "cannot write: the folder " + dir.string() + " does not exist");
    if (::access(dir.c_str(), W_OK) != 0)
        throw InputError(path, "", "cannot write: the folder " + dir.string() + " is not writable");
    if (fs::exists(p, ec) && ::access(p.c_str(), W_OK) != 0)
        throw InputError(path, "", "cannot write: the file is not writable");
}

void writeViaTemporary(const std::string& path,
                       const std::function<void(const std::string& tmpPath)>& write) {
    checkWritable(path);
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

std::string readRegularFile(const std::string& path, std::size_t maxBytes,
                            const std::string& what) {
    // O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then refuses it.
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        const int e = errno;
        if (e == ENOENT) throw InputError(path, "", "expected " + what + ", found nothing");
        throw InputError(
            path, "",
            std::string("cannot open the file: ") + std::strerror(e) + " (expected " + what + ")");
    }
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat st {};
    if (::fstat(fd, &st) != 0)
        throw InputError(path, "", std::string("cannot read the file: ") + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) throw InputError(path, "", "expected " + what + ", got a folder");
    if (!S_ISREG(st.st_mode))
        throw InputError(path, "",
                         "expected " + what + ", got a special file (a pipe, socket or device)");
    auto tooLarge = [&] {
        return InputError(path, "",
                          "expected " + what + " of at most " + std::to_string(maxBytes >> 20) +
                              " MiB, got a larger one");
    };
    if (std::uint64_t(st.st_size) > maxBytes) throw tooLarge();
    std::string bytes;
    bytes.resize(std::min<std::size_t>(std::size_t(st.st_size), maxBytes) + 1);
    std::size_t have = 0;
    for (;;) {
        if (have == bytes.size()) {
            if (have > maxBytes) throw tooLarge();
            bytes.resize(std::min(maxBytes + 1, 2 * bytes.size()));
        }
        const ssize_t n = ::read(fd, bytes.data() + have, bytes.size() - have);
        if (n < 0) {
            if (errno == EINTR) continue;
            throw InputError(path, "",
                             std::string("cannot read the file: ") + std::strerror(errno));
        }
        if (n == 0) break;
        have += std::size_t(n);
    }
    if (have > maxBytes) throw tooLarge();
    bytes.resize(have);
    return bytes;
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

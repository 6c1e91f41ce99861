#include "caustic/optimize/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/base/json_file.h"
#include "caustic/base/json_view.h"
#include "caustic/render/renderer.h"

namespace caustic {

namespace {

namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little,
              "the checkpoint payload is written as the machine holds doubles: little-endian");

constexpr const char* kMagic = "caustic-checkpoint 1\n";

std::string hex16(std::uint64_t v) {
    static const char* digits = "0123456789abcdef";
    std::string s(16, '0');
    for (int i = 15; i >= 0; --i, v >>= 4) s[i] = digits[v & 15];
    return s;
}

void writeAll(int fd, const char* data, std::size_t n, const std::string& path) {
    while (n > 0) {
        const ssize_t w = ::write(fd, data, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0)
            throw InputError(path, "", std::string("cannot write: ") + std::strerror(errno));
        data += w;
        n -= std::size_t(w);
    }
}

std::string describe(const nlohmann::json& j) {
    if (j.is_null()) return "absent";
    std::string s = j.dump();
    return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

}  // namespace

std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t h) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) {
        h ^= p[i];
        h *= 0x100000001b3ull;
    }
    return h;
}

std::string fnv1a64Hex(const void* data, std::size_t bytes) {
    return hex16(fnv1a64(data, bytes));
}

void writeCheckpoint(const std::string& path, const Checkpoint& c) {
    const std::size_t payloadBytes = c.doubles.size() * sizeof(double);
    const nlohmann::json header = {
        {"command", c.command},
        {"inputs", c.inputs},
        {"state", c.state},
        {"payload",
         {{"doubles", c.doubles.size()}, {"fnv1a64", fnv1a64Hex(c.doubles.data(), payloadBytes)}}}};
    const std::string head = kMagic + header.dump() + "\n";
    writeViaTemporary(path, [&](const std::string& tmp) {
        const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (fd < 0)
            throw InputError(path, "", std::string("cannot write: ") + std::strerror(errno));
        struct Closer {
            int fd;
            ~Closer() { ::close(fd); }
        } closer{fd};
        writeAll(fd, head.data(), head.size(), path);
        writeAll(fd, reinterpret_cast<const char*>(c.doubles.data()), payloadBytes, path);
        // On the disk before the rename: after a crash the name holds the old or the new file.
        if (::fsync(fd) != 0)
            throw InputError(path, "", std::string("cannot write: ") + std::strerror(errno));
    });
    // And the rename itself.
    const fs::path dir =
        fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
    }
}

Checkpoint readCheckpoint(const std::string& path, const std::string& command) {
    const std::size_t magic = std::strlen(kMagic);
    const std::string bytes = readRegularFile(
        path, kMaxJsonBytes + magic + kMaxCheckpointDoubles * sizeof(double), "a checkpoint");
    const std::string what = "expected a checkpoint of `caustic " + command + "`";
    if (bytes.compare(0, magic, kMagic) != 0) {
        if (bytes.rfind("caustic-checkpoint ", 0) == 0)
            throw InputError(path, "",
                             what + " in format version " + std::to_string(kCheckpointVersion) +
                                 ", got another version");
        throw InputError(path, "", what + ", got a file that is not one");
    }
    const std::size_t eol = bytes.find('\n', magic);
    if (eol == std::string::npos || eol - magic > kMaxJsonBytes)
        throw InputError(path, "", what + ", got a truncated file (no header line)");
    const nlohmann::json h = parseJsonText(bytes.substr(magic, eol - magic), path);
    if (!h.is_object()) throw InputError(path, "", what + ", got a header that is not an object");
    for (const char* key : {"command", "inputs", "state", "payload"})
        if (!h.contains(key))
            throw InputError(path, std::string("/") + key, "missing required key");
    if (!h["command"].is_string() || h["command"] != command)
        throw InputError(path, "/command", what + ", got " + describe(h["command"]));
    if (!h["inputs"].is_object() || !h["state"].is_object())
        throw InputError(path, "", what + ": inputs and state must be objects");
    const nlohmann::json& p = h["payload"];
    if (!p.is_object() || !p.contains("doubles") || !p["doubles"].is_number_unsigned() ||
        !p.contains("fnv1a64") || !p["fnv1a64"].is_string())
        throw InputError(path, "/payload", "expected {\"doubles\": N, \"fnv1a64\": HEX}");
    const std::uint64_t n = p["doubles"].get<std::uint64_t>();
    const std::size_t have = bytes.size() - eol - 1;
    if (n > kMaxCheckpointDoubles || have != n * sizeof(double))
        throw InputError(path, "/payload/doubles",
                         what + " with " + std::to_string(n) + " doubles after the header, got " +
                             std::to_string(have) + " bytes (a truncated or damaged file)");
    Checkpoint c;
    c.command = command;
    c.inputs = h["inputs"];
    c.state = h["state"];
    c.doubles.resize(n);
    if (have > 0) std::memcpy(c.doubles.data(), bytes.data() + eol + 1, have);
    if (fnv1a64Hex(c.doubles.data(), have) != p["fnv1a64"].get<std::string>())
        throw InputError(path, "/payload/fnv1a64",
                         what + " whose payload matches its hash, got a damaged one");
    return c;
}

std::string firstDifference(const nlohmann::json& a, const nlohmann::json& b) {
    if (a.is_object() && b.is_object()) {
        for (auto it = a.begin(); it != a.end(); ++it) {
            const std::string key = "/" + detail::JsonView::escape(it.key());
            if (!b.contains(it.key())) return key;
            const std::string d = firstDifference(it.value(), b[it.key()]);
            if (!d.empty() || it.value() != b[it.key()]) return key + d;
        }
        for (auto it = b.begin(); it != b.end(); ++it)
            if (!a.contains(it.key())) return "/" + detail::JsonView::escape(it.key());
        return "";
    }
    if (a.is_array() && b.is_array()) {
        for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
            const std::string d = firstDifference(a[i], b[i]);
            if (!d.empty() || a[i] != b[i]) return "/" + std::to_string(i) + d;
        }
        if (a.size() != b.size()) return "/" + std::to_string(std::min(a.size(), b.size()));
        return "";
    }
    return "";  // leaves: the caller compares them
}

void requireSameInputs(const Checkpoint& c, const nlohmann::json& inputs, const std::string& path) {
    if (c.inputs == inputs) return;
    const std::string at = firstDifference(c.inputs, inputs);
    const nlohmann::json::json_pointer ptr(at);
    const nlohmann::json was = c.inputs.contains(ptr) ? c.inputs[ptr] : nlohmann::json();
    const nlohmann::json now = inputs.contains(ptr) ? inputs[ptr] : nlohmann::json();
    throw InputError(path, "/inputs" + at,
                     "expected the inputs of the interrupted run, got other ones (" +
                         describe(was) + " then, " + describe(now) +
                         " now); start again with --force");
}

nlohmann::json renderCheckpointInputs(const Renderer& r) {
    const RenderSettings& rs = r.settings();
    const Sampler k = rs.sampler.kind;
    return {{"samples_per_patch", rs.samplesPerPatch},
            {"splat", rs.splat == SplatKind::Nearest ? "nearest" : "bilinear"},
            {"sampler", k == Sampler::Hammersley ? "hammersley"
                        : k == Sampler::Random   ? "random"
                                                 : "jittered"},
            {"sampler_seed", rs.sampler.seed},
            {"accumulation", rs.accumulation == Accumulation::Double ? "double" : "float"},
            {"backend", r.name()}};
}

}  // namespace caustic

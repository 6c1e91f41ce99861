// Checkpoints of long runs (docs/checkpoint.md): what a run needs to continue exactly where
// it stopped, in one file written atomically (a temporary file, flushed to the disk, renamed
// over the last checkpoint), so that a kill at any moment leaves the last complete one.
//
// The file: one text line "caustic-checkpoint 1\n", one line of JSON (the header), then the
// payload: `doubles` as little-endian IEEE 754 binary64, bit for bit (NaN and -0 included).
// The header is {"command": ..., "inputs": {...}, "state": {...}, "payload": {"doubles": N,
// "fnv1a64": "<16 hex digits>"}}; the hash catches a truncated or damaged payload.
//
// A command puts in `inputs` everything its result depends on, and in `state` (and
// `doubles`) how far it got; a resume compares the inputs key by key (requireSameInputs) and
// refuses a checkpoint of other inputs, naming the first key that differs.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace caustic {

inline constexpr int kCheckpointVersion = 1;
// The header is read with the limits of every JSON input (json_file.h); the payload may hold
// up to 2^28 doubles (2 GiB).
inline constexpr std::uint64_t kMaxCheckpointDoubles = std::uint64_t(1) << 28;

struct Checkpoint {
    std::string command;                               // "tolerance", "design"
    nlohmann::json inputs = nlohmann::json::object();  // what the result depends on
    nlohmann::json state = nlohmann::json::object();   // how far the run got
    std::vector<double> doubles;                       // numbers that must come back exactly
};

// Writes `c` to `path` atomically and durably (fsync of the file before the rename, and of
// the folder after). InputError(path, ...) when the folder cannot be written.
void writeCheckpoint(const std::string& path, const Checkpoint& c);

// Reads a checkpoint of `command`. InputError(path, pointer, ...) for a file that is not a
// checkpoint, of another version or command, truncated, or whose payload fails its hash.
Checkpoint readCheckpoint(const std::string& path, const std::string& command);

// The JSON pointer of the first place where `a` and `b` differ ("" when they are equal),
// in `a`'s key order; numbers compare by value.
std::string firstDifference(const nlohmann::json& a, const nlohmann::json& b);

// Raises InputError(path, "/inputs<pointer>", ...) naming the first input that differs
// between the checkpoint and the run that would resume it, with both values.
void requireSameInputs(const Checkpoint& c, const nlohmann::json& inputs, const std::string& path);

// FNV-1a, 64 bits, of `bytes` bytes, continuing from `h` (the offset basis to start; a
// previous result to hash several buffers as one).
inline constexpr std::uint64_t kFnv1a64Basis = 0xcbf29ce484222325ull;
std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t h = kFnv1a64Basis);

// FNV-1a, 64 bits, as 16 lower-case hex digits: a fingerprint of input data (a surface's
// heights, a target's pixels) for `inputs`, not a cryptographic hash.
std::string fnv1a64Hex(const void* data, std::size_t bytes);

class Renderer;

// The render settings a checkpoint's numbers depend on, for its inputs: samples_per_patch,
// splat, sampler, sampler_seed, accumulation and backend (the renderer's name: CPU and CUDA
// images differ in the last bits).
nlohmann::json renderCheckpointInputs(const Renderer& renderer);

// When the next checkpoint is due: every `intervalS` seconds from the start or the last
// mark(). intervalS = 0 makes every check due.
class CheckpointClock {
  public:
    explicit CheckpointClock(double intervalS)
        : intervalS_(intervalS), last_(std::chrono::steady_clock::now()) {}
    bool due() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - last_).count() >=
               intervalS_;
    }
    void mark() { last_ = std::chrono::steady_clock::now(); }
    double intervalS() const { return intervalS_; }

  private:
    double intervalS_;
    std::chrono::steady_clock::time_point last_;
};

}  // namespace caustic

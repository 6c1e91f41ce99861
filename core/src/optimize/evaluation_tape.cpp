#include "caustic/optimize/evaluation_tape.h"

#include <algorithm>
#include <cstring>

#include "caustic/base/error.h"
#include "caustic/optimize/checkpoint.h"

namespace caustic {

namespace {

// 53 bits: every such integer is a double exactly, so the key survives any copy of the tape.
double keyAsDouble(std::uint64_t key) {
    return static_cast<double>(key >> 11);
}

// FNV-1a over the inputs' 64-bit words, each mixed first (a multiply and a shift, so that a
// change in any bit of a word reaches the key's 53 high bits): 8 times fewer steps than over
// their bytes, for inputs that are megabytes at large grids.
std::uint64_t hashWords(const double* x, std::size_t n, std::uint64_t h) {
    for (std::size_t i = 0; i < n; ++i) {
        std::uint64_t w;
        std::memcpy(&w, x + i, sizeof w);
        w *= 0xff51afd7ed558ccdull;
        w ^= w >> 33;
        h ^= w;
        h *= 0x100000001b3ull;
    }
    return h;
}

}  // namespace

std::uint64_t tapeKey(TapeCall call, const double* x, std::size_t n, const double* y,
                      std::size_t ny) {
    const std::uint32_t tag = static_cast<std::uint32_t>(call);
    std::uint64_t h = fnv1a64(&tag, sizeof tag);
    const std::uint64_t sizes[2] = {n, ny};
    h = fnv1a64(sizes, sizeof sizes, h);
    if (n) h = hashWords(x, n, h);
    if (ny) h = hashWords(y, ny, h);
    return h;
}

EvaluationTape::EvaluationTape(std::vector<double> recorded, std::string source)
    : data_(std::move(recorded)), replayEnd_(data_.size()), source_(std::move(source)) {}

bool EvaluationTape::replay(std::uint64_t key, double* out, std::size_t n) {
    if (!replaying()) return false;
    ++calls_;
    if (data_.size() - cursor_ < n + 1 || data_[cursor_] != keyAsDouble(key))
        throw InputError(source_, "/payload",
                         "expected the evaluations of this run, but call " +
                             std::to_string(calls_) +
                             " of the recorded run had other inputs (a checkpoint of another "
                             "build or machine?); start the run again instead of resuming it");
    std::copy_n(data_.begin() + std::ptrdiff_t(cursor_ + 1), n, out);
    cursor_ += n + 1;
    return true;
}

void EvaluationTape::record(std::uint64_t key, const double* out, std::size_t n) {
    CAUSTIC_CHECK(!replaying());
    data_.push_back(keyAsDouble(key));
    data_.insert(data_.end(), out, out + n);
    cursor_ = data_.size();
}

double EvaluationTape::seconds(double liveSeconds) {
    const std::uint64_t key = tapeKey(TapeCall::Seconds, nullptr, 0);
    double s = 0;
    if (replay(key, &s, 1)) {
        offsetS_ = s - liveSeconds;
        return s;
    }
    s = liveSeconds + offsetS_;
    record(key, &s, 1);
    return s;
}

}  // namespace caustic

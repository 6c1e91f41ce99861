#include "caustic/optimize/evaluation_tape.h"

#include <algorithm>

#include "caustic/base/error.h"
#include "caustic/optimize/checkpoint.h"

namespace caustic {

namespace {

// 53 bits: every such integer is a double exactly, so the key survives any copy of the tape.
double keyAsDouble(std::uint64_t key) {
    return static_cast<double>(key >> 11);
}

}  // namespace

std::uint64_t tapeKey(TapeCall call, const double* x, std::size_t n, const double* y,
                      std::size_t ny) {
    const std::uint32_t tag = static_cast<std::uint32_t>(call);
    std::uint64_t h = fnv1a64(&tag, sizeof tag);
    const std::uint64_t sizes[2] = {n, ny};
    h = fnv1a64(sizes, sizeof sizes, h);
    if (n) h = fnv1a64(x, n * sizeof(double), h);
    if (ny) h = fnv1a64(y, ny * sizeof(double), h);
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

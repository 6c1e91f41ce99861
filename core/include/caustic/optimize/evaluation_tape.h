// The record of a run's evaluations, for resuming it exactly (docs/checkpoint.md).
//
// A design run is a deterministic function of its inputs and of what its evaluations return
// (renders reduced to MSEs, gradients, Jacobian products). Objective and ImageFit given a
// tape append each call's outputs to it; a run given a tape recorded earlier takes the
// outputs of its first calls from the tape instead of rendering (replay), then records on.
// The optimizer's own arithmetic is done again on the same numbers, so its state at the end
// of the tape is the recorded run's bit for bit, whatever that state is (Gauss-Newton's trust
// region and CG path, NLopt's L-BFGS memory, SPSA's gain schedule and blocking).
//
// Each entry is a key (53 bits of an FNV-1a hash of the call's inputs, over their 64-bit
// words, as an exact double)
// followed by the call's outputs. A replayed call whose inputs hash differently raises
// InputError(source, "/payload", ...): the run that wrote the tape took another path (another
// build, another machine's arithmetic), and its outputs would not be this run's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace caustic {

// The keys' kinds, so that a tape out of step is caught at its first misplaced entry.
enum class TapeCall : std::uint32_t {
    Values = 1,       // BatchFunction::evaluate: one value per point
    FitValue,         // ImageFit::value
    FitValues,        // ImageFit::values
    FitGradient,      // ImageFit::valueAndGradient
    FitJacobian,      // ImageFit::residualJacobianVector: nothing recorded but the key
    FitJacobianT,     // ImageFit::residualJacobianTransposeVector
    Seconds,          // EvaluationTape::seconds
    RobustValue,      // RobustFitProblem::residual: the mean over the perturbations
    RobustValues,     // RobustFitProblem::values
    RobustJacobian,   // RobustFitProblem::jacobianVector: nothing recorded but the key
    RobustJacobianT,  // RobustFitProblem::jacobianTransposeVector: the sum over them
    FitNormal,        // ImageFit::residualNormalProduct
    RobustNormal,     // RobustFitProblem::normalProduct: the sum over the perturbations
};

// The key of a call of kind `call` on x[0..n) (and y[0..ny), if given).
std::uint64_t tapeKey(TapeCall call, const double* x, std::size_t n, const double* y = nullptr,
                      std::size_t ny = 0);

class EvaluationTape;

// tapeKey where there is a tape, else 0 without hashing (the inputs of a Gauss-Newton step's
// products are megabytes at large grids).
inline std::uint64_t keyFor(const EvaluationTape* tape, TapeCall call, const double* x,
                            std::size_t n, const double* y = nullptr, std::size_t ny = 0) {
    return tape ? tapeKey(call, x, n, y, ny) : 0;
}

class EvaluationTape {
  public:
    EvaluationTape() = default;
    // A tape to replay (EvaluationTape::data() of an earlier run); `source` names it in errors.
    EvaluationTape(std::vector<double> recorded, std::string source);

    // True while recorded entries remain: the next calls take their outputs from the tape.
    bool replaying() const { return cursor_ < data_.size(); }

    // While replaying: checks the next entry's key, copies its n outputs to `out` and returns
    // true. Otherwise returns false, and the caller computes the outputs and record()s them.
    bool replay(std::uint64_t key, double* out, std::size_t n);
    void record(std::uint64_t key, const double* out, std::size_t n);

    // The seconds a progress record shows, continued across processes: recorded as
    // `liveSeconds` (this process's clock) plus the offset that makes a resumed run's clock
    // go on from its last replayed value; replayed as recorded.
    double seconds(double liveSeconds);

    // Every entry so far, recorded and replayed, in order: what a checkpoint keeps.
    const std::vector<double>& data() const { return data_; }
    std::size_t replayedDoubles() const { return replayEnd_; }

  private:
    std::vector<double> data_;
    std::size_t cursor_ = 0, replayEnd_ = 0;
    std::string source_;
    std::int64_t calls_ = 0;
    double offsetS_ = 0;
};

// Runs `compute` (which fills out[0..n)) unless the tape replays the call; records it when
// the tape is recording. A null tape: compute alone.
template <typename Compute>
void taped(EvaluationTape* tape, std::uint64_t key, double* out, std::size_t n, Compute&& compute) {
    if (tape && tape->replay(key, out, n)) return;
    compute();
    if (tape) tape->record(key, out, n);
}

}  // namespace caustic

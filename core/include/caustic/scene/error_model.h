// Manufacturing error models on the control heights of a B-spline surface.
//
// A trial's error is precisionMm * e, where e is a unit error field on the nx*ny control
// points (x fastest):
//   uniform:     e_ij independent, uniform on [-1, 1)    -> +-precision (the paper's model)
//   gaussian:    e_ij independent, standard normal       -> sigma = precision
//   correlated:  e zero-mean Gaussian with unit variance and correlation
//                corr(e_a, e_b) = exp(-|p_a - p_b|^2 / l^2), p the control points' x,y in mm
//                and l the correlation length in mm (the distance where it falls to 1/e)
//                -> sigma = precision, smooth over l (a machine's drift, not its jitter)
// The unit field of trial t is a pure function of (seed, t): any thread may draw any trial,
// and every precision scales the same fields (common random numbers across precisions).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "caustic/scene/surface.h"

namespace caustic {

enum class ErrorModelKind : int { Uniform = 0, Gaussian = 1, Correlated = 2 };

struct ErrorModel {
    ErrorModelKind kind = ErrorModelKind::Uniform;
    double correlationLengthMm = 10;  // correlated only, > 0
};

const char* errorModelName(ErrorModelKind kind);  // "uniform", "gaussian", "correlated"

// A scene's tolerance model: what its optional "tolerance" section says of the machine (the
// keys model, correlation_length_mm and precision_mm, docs/tolerance.md), read alike by the
// tolerance study and by a robust design (docs/design.md). precisionsMm: one value or a list,
// each >= 0 mm, in the order given.
inline constexpr int kMaxTolerancePrecisions = 16;
struct ToleranceModel {
    ErrorModel model;
    std::vector<double> precisionsMm{0.02};
};
// Absent keys keep the defaults above; the section's other keys are not looked at (the study
// checks them). Raises InputError naming `file` and /tolerance/<key> for a malformed value.
ToleranceModel readToleranceModel(const nlohmann::json& scene, const std::string& file);

// SplitMix64 (Steele, Lea and Flood 2014): a small, fast, well-mixed 64-bit stream.
struct SplitMix64 {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double unit() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

// The stream of trial `trial` under `seed`: well separated for neighbouring (seed, trial).
SplitMix64 trialStream(std::uint64_t seed, std::uint64_t trial);

class ErrorFieldSampler {
  public:
    // Raises nothing; model.correlationLengthMm must be > 0 for the correlated model.
    ErrorFieldSampler(const SurfaceGrid& grid, const ErrorModel& model, std::uint64_t seed);

    // Writes the unit error field of `trial` (the grid's parameterCount() values, dimensionless):
    // at the control points or vertices (x fastest), or for facets the plane each facet takes
    // through the field at its four corners (heights, then rises along x and y).
    void unitField(std::uint64_t trial, double* out) const;

    const SurfaceGrid& grid() const { return grid_; }
    const ErrorModel& model() const { return model_; }

  private:
    // The field at an nx x ny grid of points of the grid's pitch.
    void pointField(std::uint64_t trial, int nx, int ny, double* out) const;

    SurfaceGrid grid_;
    ErrorModel model_;
    std::uint64_t seed_;
    // Correlated: symmetric square roots of the per-axis correlation matrices (n x n,
    // row-major). The Gaussian kernel factors over x and y, so the field is Sy W Sx^T with W
    // white: exact, and O(n^3) per trial instead of a (nx*ny)^2 Cholesky factor.
    std::vector<double> sqrtX_, sqrtY_;
};

// The height error on the surface (not on the control points) of a control-height error
// field `errorMm`: its RMS and largest magnitude over 4 x 4 points per patch, in mm.
struct SurfaceError {
    double rmsMm = 0, maxMm = 0;
};
SurfaceError surfaceError(const SurfaceGrid& grid, const double* errorMm);

}  // namespace caustic

// The milling-tolerance Monte Carlo study of a design (docs/tolerance.md).
//
// For each precision p of `precisionsMm`, `trials` trials perturb the nominal control heights
// by p times a unit error field (error_model.h), re-render the caustic through the batch
// Renderer interface and measure it (image_metrics.h). All renders share the renderer, so the
// nominal and every trial see the same light samples (common random numbers), and trial t
// uses the same unit field at every precision. Then:
//   - a summary of every metric and the yield of every spec with its Wilson interval;
//   - the typical trial (primary metric nearest its median) and the worst one, re-rendered;
//   - a sensitivity map: the control grid cut into R x R regions, each perturbed alone with
//     the study's first `sensitivityTrials` fields; the mean MSE against the nominal that
//     errors in that region alone cause;
//   - a sweep: `sweepTrials` trials at each precision of `sweepMm` (summaries and yields);
//   - a noise floor: the nominal surface re-rendered on the CPU with jittered samples (seeds
//     1..noiseFloorRenders) instead of the renderer's, measured like a trial: the metrics'
//     values for sampling noise alone.
// The primary metric is the first spec's (relrms_nominal when there is no spec).
// Same inputs and seed: the same numbers, whatever the thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "caustic/base/image.h"
#include "caustic/design_folder.h"
#include "caustic/image_metrics.h"
#include "caustic/render/renderer.h"
#include "caustic/scene/error_model.h"
#include "caustic/tolerance_spec.h"
#include "caustic/tolerance_stats.h"

namespace caustic {

struct ToleranceOptions {
    ErrorModel model;
    std::vector<double> precisionsMm{0.02};  // >= 0 each
    int trials = 200;
    std::uint64_t seed = 0;
    std::vector<Spec> specs;                                         // empty: relrms_nominal <= 0.1
    std::vector<double> sweepMm{0.005, 0.01, 0.02, 0.05, 0.1, 0.2};  // > 0 each
    int sweepTrials = 32;                                            // 0: no sweep
    int sensitivityRegions = 8;  // per axis, capped at the control points; 0: no map
    int sensitivityTrials = 2;
    int noiseFloorRenders = 4;      // re-renders of the nominal with other samples; 0: none
    double supportFraction = 0.01;  // the target's support: target > this * its peak
    double metricBlurPx = 1.0;      // smoothing of the renders before the metrics (pixels)
    double yieldGoal = 0.9;         // for the required precision read off the sweep
    int samplesPerPatch = 0;        // 0: twice the scene's (the renderer decides; recorded)
    int threads = 0;                // 0: all cores
    int batch = 0;                  // trials per render call; 0: by memory, at most 256
};

// Bounds of a study, checked with the user's numbers before the first render: every trial's
// record stays in memory (and in the checkpoint), so the renders in all are bounded too.
inline constexpr int kMaxStudyPrecisions = kMaxTolerancePrecisions;
inline constexpr int kMaxSweepPrecisions = 32;
inline constexpr int kMaxSpecs = 16;
inline constexpr long long kMaxStudyRenders = 10'000'000;

// The renders a study of these options makes on `grid`: the nominal, then per precision its
// trials, the typical and worst trials and the sensitivity map, then the sweep's trials
// beyond those a study already made.
long long studyRenderCount(const ToleranceOptions& options, const SurfaceGrid& grid);

// Raises InputError(file, "/tolerance", ...) naming the limit when studyRenderCount exceeds
// kMaxStudyRenders (the list lengths are checked where they are read).
void checkStudyBounds(const ToleranceOptions& options, const SurfaceGrid& grid,
                      const std::string& file);

// Reads the scene's optional "tolerance" section into `options` (keys: precision_mm,
// model, correlation_length_mm, trials, seed, spec, sweep_mm, sweep_trials,
// sensitivity_regions, sensitivity_trials, noise_floor_renders, support_fraction,
// metric_blur_px, yield_goal, samples_per_patch).
// Raises InputError naming the key for anything malformed or unknown.
void readToleranceSection(const nlohmann::json& scene, const std::string& file,
                          ToleranceOptions* options);

// The specs in force: options.specs, or the default relrms_nominal <= 0.1.
std::vector<Spec> effectiveSpecs(const ToleranceOptions& options);

struct TrialRecord {
    int trial = 0;
    MetricValues values{};
};

// Trials at one precision with their statistics.
struct PrecisionResult {
    double precisionMm = 0;
    std::vector<TrialRecord> trials;
    std::vector<MetricSummary> summaries;  // kMetricCount
    std::vector<int> passes;               // per spec, then all specs together (last)
    std::vector<Interval> yields;          // Wilson 95% of passes / trials, same order
};

struct SensitivityMap {
    int regionsX = 0, regionsY = 0;
    std::vector<int> controlEdgesX, controlEdgesY;  // region a holds control i in [e[a], e[a+1])
    std::vector<double> xEdgesMm, yEdgesMm;         // the regions' extent (Greville +- pitch/2)
    std::vector<double> mseNominal;                 // regionsX*regionsY, x fastest, (W/mm^2)^2
    std::vector<double> relRmsNominal;              // sqrt(mse) / mean nominal irradiance
    double rssRelRmsNominal = 0;  // sqrt(sum of region MSEs) / mean: the additive estimate
};

struct Study : PrecisionResult {
    int typicalTrial = -1, worstTrial = -1;
    Image typical, worst;                                  // their caustics, W/mm^2
    std::vector<double> typicalHeightsMm, worstHeightsMm;  // their perturbed surfaces
    SensitivityMap sensitivity;
};

struct ToleranceTiming {
    double renderS = 0, metricsS = 0, totalS = 0;
    int renders = 0;
};

struct ToleranceResult {
    ToleranceOptions options;
    std::vector<Spec> specs;
    int primaryMetric = 0;
    std::string backend;
    int samplesPerPatch = 0;
    Image nominal, target;
    MetricValues nominalValues{};
    MetricValues noiseFloor{};  // mean over the noise-floor renders; NaN when there are none
    double sourceFluxW = 0;
    double targetFluxW = 0;  // sum of the target times the pixel area
    std::vector<unsigned char> support;
    std::vector<Study> studies;
    std::vector<PrecisionResult> sweep;
    double requiredPrecisionMm = -1;  // largest swept precision whose yield (all specs) meets
                                      // the goal with every smaller one; -1 if none
    ToleranceTiming timing;           // not part of the report files (they are reproducible)
};

// Progress: renders done of the total, and what is being done.
using ToleranceProgress = std::function<void(int done, int total, const char* phase)>;

// The renderer must have been made for design.loaded.scene and design.surface.grid(). The
// flux onto the surface (the efficiency's denominator) is computed on the CPU with the
// renderer's settings.
ToleranceResult runToleranceStudy(Renderer& renderer, const DesignFolder& design,
                                  const ToleranceOptions& options,
                                  const ToleranceProgress& progress = {});

// The work a study has done, in the order it did it: the records of each run of trials (a
// precision's trials, then each sensitivity region, then each sweep point's new trials) and
// the noise floor. tolerance_checkpoint.h keeps it in a checkpoint.
struct StudyJournal {
    // Trials [first, first + records.size()) at precisionMm, errors only in the control points
    // [i0, i1) x [j0, j1) (all of them when i1 == 0).
    struct Run {
        double precisionMm = 0;
        int first = 0;
        int i0 = 0, i1 = 0, j0 = 0, j1 = 0;
        std::vector<TrialRecord> records;
    };
    std::vector<Run> runs;
    bool haveNoiseFloor = false;
    MetricValues noiseFloor{};

    long long trialRenders() const;  // records in all runs
};

// How a study can be interrupted and resumed (the command line's --resume).
// Processes that share one study (MPI ranks; plugin/cli/mpi_ranks.h): each renders its share
// of every batch of trials, and the records are exchanged so that every process holds all of
// them in trial order and computes the same result, bit for bit the one process's (a trial's
// error field and light samples are fixed by its index). One process, the default, exchanges
// nothing.
struct StudyRanks {
    int rank = 0, size = 1;
    // *all = every rank's `mine`, one after another in rank order, on every rank.
    std::function<void(const std::vector<double>& mine, std::vector<double>* all)> gather;
    // Rank 0's value, on every rank.
    std::function<int(int)> broadcast;
    // Whether `b` holds on every rank, on every rank.
    std::function<bool(bool)> all;
};

struct StudyControl {
    // The journal of an interrupted study of the same inputs: its records are taken instead
    // of rendered again, so the result is bit for bit the uninterrupted study's. Its runs must
    // be this study's first runs, all complete but the last; an InputError naming resumeFile
    // and the run says otherwise.
    const StudyJournal* resume = nullptr;
    std::string resumeFile;
    // Called after every batch of trials with all the work done so far (the resumed work
    // included); returning false stops the study there.
    std::function<bool(const StudyJournal&)> afterBatch;
    // > 0: batches are cut to take about this long each, so that afterBatch comes that often.
    // An image is the same bits in a batch of any size (the CPU renders a batch one surface
    // at a time; CudaRenderer.BatchedEqualsOneByOneBitForBit), so the numbers are too.
    double batchSeconds = 0;
    // The processes sharing the study; afterBatch is called on each, and the study stops where
    // any of them says so.
    StudyRanks ranks;
};

// The study as above, with `control`. Empty when afterBatch stopped it.
std::optional<ToleranceResult> runToleranceStudy(Renderer& renderer, const DesignFolder& design,
                                                 const ToleranceOptions& options,
                                                 const ToleranceProgress& progress,
                                                 const StudyControl& control);

}  // namespace caustic

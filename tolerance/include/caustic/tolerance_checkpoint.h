// The tolerance study's checkpoint (docs/checkpoint.md): checkpoint.h's file, in the report
// folder as kToleranceCheckpointFile while a study runs, with
//   inputs   {"design": fingerprints of the scene as read, the surface's heights and the
//             target's pixels; "options": every study option that shapes the numbers;
//             "render": samples per patch, splat, sampler, its seed, accumulation, backend}
//   state    {"metrics": kMetricCount, "runs": [{"precision_mm", "first", "region":
//             [i0, i1, j0, j1], "trials", "offset"}, ...], "noise_floor": offset or null}
//   doubles  each run's records, kMetricCount values per trial (offset: the first one's
//             index), then the noise floor's kMetricCount values
// A study resumed from it makes exactly the numbers, files and report of the uninterrupted
// study (tests/tolerance/resume_test.cpp).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "caustic/design_folder.h"
#include "caustic/optimize/checkpoint.h"
#include "caustic/render/renderer.h"
#include "caustic/tolerance_study.h"

namespace caustic {

inline constexpr const char* kToleranceCheckpointFile = "checkpoint.bin";

// What the study's numbers depend on (threads do not count: they change no number).
nlohmann::json toleranceCheckpointInputs(const DesignFolder& design,
                                         const ToleranceOptions& options, const Renderer& renderer);

Checkpoint toleranceCheckpoint(const nlohmann::json& inputs, const StudyJournal& journal);

// The journal of a checkpoint read by readCheckpoint(path, "tolerance"); InputError(path,
// pointer, ...) for a state that does not describe one.
StudyJournal journalFromCheckpoint(const Checkpoint& checkpoint, const std::string& path);

}  // namespace caustic

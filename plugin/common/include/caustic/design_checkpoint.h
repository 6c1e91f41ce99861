// The design run's checkpoint (docs/checkpoint.md): checkpoint.h's file, in the design folder
// as kDesignCheckpointFile while a run goes on, with
//   inputs   {"scene_fnv1a64" (the scene as read), "surface_fnv1a64" (the start's heights),
//             "target_fnv1a64" (the target's pixels), "reference_fnv1a64" (the surface of
//             --reference, or null), "control_points", "target_pixels", "optimizer" (the
//             settings in force, designConfigToJson, and the keys given), "render" (samples
//             per patch, splat, sampler, its seed, accumulation, backend)}
//   state    {"records": progress records so far, "progress_done": the progress bar's count,
//             "tape_doubles": the payload's length}
//   doubles  the run's evaluation tape (evaluation_tape.h)
// runDesign given the tape continues the run to the result of an uninterrupted one, bit for
// bit (tests/core/design_resume_test.cpp, tests/cli/design_resume_test.cpp).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "caustic/base/image.h"
#include "caustic/design/design.h"
#include "caustic/optimize/checkpoint.h"
#include "caustic/optimize/evaluation_tape.h"
#include "caustic/render/renderer.h"
#include "caustic/scene/surface.h"

namespace caustic {

inline constexpr const char* kDesignCheckpointFile = "checkpoint.bin";

// What the run's numbers depend on (threads do not count: they change no number). reference:
// the surface the convergence record's geometry columns compare against, or null.
nlohmann::json designCheckpointInputs(const nlohmann::json& rawScene, const Surface& start,
                                      const Image& relativeTarget, const DesignConfig& config,
                                      const Renderer& renderer, const Surface* reference = nullptr);

// How far the front end got. The replayed run sends its progress records again, exactly as
// recorded (their seconds too), so convergence.csv is rebuilt from them; the first `records`
// of them are not news for a progress display.
struct DesignProgress {
    std::int64_t records = 0;       // progress records received (replayed ones included)
    std::int64_t progressDone = 0;  // the progress bar's last count
};

Checkpoint designCheckpoint(const nlohmann::json& inputs, const EvaluationTape& tape,
                            const DesignProgress& progress);

// A checkpoint read by readCheckpoint(path, "design"): its tape, to replay, and progress.
// InputError(path, pointer, ...) for a state that does not describe one.
struct ResumedDesign {
    EvaluationTape tape;
    DesignProgress progress;
};
ResumedDesign resumedDesign(const Checkpoint& checkpoint, const std::string& path);

// What a design run does with its output folder, from what it holds (a design, a checkpoint)
// and what was asked: start a new run (removing a checkpoint given up with `force`) or resume
// the checkpoint's. Raises InputError(folder, ...) for a checkpoint without resume or force,
// and for resume with a finished design and no checkpoint; the hints ("--resume", "--force",
// "resume=True", "force=True") say how to ask. Then prepareDesignFolder's checks.
enum class DesignStart { New, Resume };
DesignStart prepareDesignRun(const std::string& folder, bool resume, bool force,
                             const std::string& resumeHint, const std::string& forceHint);

}  // namespace caustic

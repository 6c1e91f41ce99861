#include "caustic/design_checkpoint.h"

#include <filesystem>

#include "caustic/base/error.h"
#include "caustic/base/json_view.h"
#include "caustic/design_output.h"

namespace caustic {

namespace {

namespace fs = std::filesystem;

template <typename T>
std::string fingerprint(const std::vector<T>& v) {
    return fnv1a64Hex(v.data(), v.size() * sizeof(T));
}

}  // namespace

nlohmann::json designCheckpointInputs(const nlohmann::json& rawScene, const Surface& start,
                                      const Image& relativeTarget, const DesignConfig& config,
                                      const Renderer& renderer, const Surface* reference) {
    const std::string scene = rawScene.dump();
    nlohmann::json optimizer = designConfigToJson(config);
    optimizer["given_keys"] = config.givenKeys;
    return {{"scene_fnv1a64", fnv1a64Hex(scene.data(), scene.size())},
            {"surface_fnv1a64", fingerprint(start.heightsMm())},
            {"target_fnv1a64", fingerprint(relativeTarget.pixels)},
            {"reference_fnv1a64",
             reference ? nlohmann::json(fingerprint(reference->heightsMm())) : nullptr},
            {"control_points", {start.nx(), start.ny()}},
            {"target_pixels", {relativeTarget.width, relativeTarget.height}},
            {"optimizer", optimizer},
            {"render", renderCheckpointInputs(renderer)}};
}

Checkpoint designCheckpoint(const nlohmann::json& inputs, const EvaluationTape& tape,
                            const DesignProgress& p) {
    Checkpoint c;
    c.command = "design";
    c.inputs = inputs;
    c.doubles = tape.data();
    c.state = {{"records", p.records},
               {"progress_done", p.progressDone},
               {"tape_doubles", c.doubles.size()}};
    return c;
}

ResumedDesign resumedDesign(const Checkpoint& c, const std::string& path) {
    const detail::JsonView state(c.state, path, "/state");
    state.onlyKeys({"records", "progress_done", "tape_doubles"});
    ResumedDesign r;
    r.progress.records = state.at("records", "a count of progress records").integer(0, 1ll << 40);
    r.progress.progressDone =
        state.at("progress_done", "the progress bar's count").integer(0, 1ll << 40);
    const long long n = static_cast<long long>(c.doubles.size());
    state.at("tape_doubles", "the payload's length").integer(n, n);
    r.tape = EvaluationTape(c.doubles, path);
    return r;
}

DesignStart prepareDesignRun(const std::string& folder, bool resume, bool force,
                             const std::string& resumeHint, const std::string& forceHint) {
    const fs::path checkpoint = fs::path(folder) / kDesignCheckpointFile;
    std::error_code ec;
    const bool interrupted = fs::exists(checkpoint, ec);
    if (interrupted && !resume && !force)
        throw InputError(folder, "",
                         std::string("expected a new design folder, found an interrupted run in "
                                     "it (") +
                             kDesignCheckpointFile + "); pass " + resumeHint +
                             " to continue it or " + forceHint + " to start again");
    if (!interrupted && resume && !force && !existingDesignFiles(folder).empty())
        throw InputError(folder, "",
                         "expected an interrupted run, found a finished design and nothing to "
                         "resume; pass " +
                             forceHint + " to run it again");
    const bool resuming = interrupted && resume && !force;
    // A resumed run replaces the best-so-far design its interruption wrote.
    prepareDesignFolder(folder, force || resuming, forceHint);
    if (interrupted && !resuming) fs::remove(checkpoint, ec);  // given up
    return resuming ? DesignStart::Resume : DesignStart::New;
}

}  // namespace caustic

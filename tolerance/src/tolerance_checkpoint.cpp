#include "caustic/tolerance_checkpoint.h"

#include <cstring>

#include "caustic/base/error.h"
#include "caustic/base/json_view.h"

namespace caustic {

namespace {

template <typename T>
std::string fingerprint(const std::vector<T>& v) {
    return fnv1a64Hex(v.data(), v.size() * sizeof(T));
}

}  // namespace

nlohmann::json toleranceCheckpointInputs(const DesignFolder& d, const ToleranceOptions& o,
                                         const Renderer& r) {
    const std::string scene = d.loaded.raw.dump();
    nlohmann::json specs = nlohmann::json::array();
    for (const Spec& s : effectiveSpecs(o)) specs.push_back(s.text);
    return {{"design",
             {{"scene_fnv1a64", fnv1a64Hex(scene.data(), scene.size())},
              {"surface_fnv1a64", fingerprint(d.surface.heightsMm())},
              {"target_fnv1a64", fingerprint(d.target.pixels)},
              {"control_points", {d.surface.nx(), d.surface.ny()}},
              {"target_pixels", {d.target.width, d.target.height}}}},
            {"options",
             {{"precision_mm", o.precisionsMm},
              {"model", errorModelName(o.model.kind)},
              {"correlation_length_mm", o.model.correlationLengthMm},
              {"trials", o.trials},
              {"seed", o.seed},
              {"spec", specs},
              {"sweep_mm", o.sweepMm},
              {"sweep_trials", o.sweepTrials},
              {"sensitivity_regions", o.sensitivityRegions},
              {"sensitivity_trials", o.sensitivityTrials},
              {"noise_floor_renders", o.noiseFloorRenders},
              {"support_fraction", o.supportFraction},
              {"metric_blur_px", o.metricBlurPx},
              {"yield_goal", o.yieldGoal}}},
            {"render", renderCheckpointInputs(r)}};
}

Checkpoint toleranceCheckpoint(const nlohmann::json& inputs, const StudyJournal& j) {
    Checkpoint c;
    c.command = "tolerance";
    c.inputs = inputs;
    nlohmann::json runs = nlohmann::json::array();
    c.doubles.reserve(std::size_t(j.trialRenders() + 1) * kMetricCount);
    for (const StudyJournal::Run& r : j.runs) {
        runs.push_back({{"precision_mm", r.precisionMm},
                        {"first", r.first},
                        {"region", {r.i0, r.i1, r.j0, r.j1}},
                        {"trials", r.records.size()},
                        {"offset", c.doubles.size()}});
        for (const TrialRecord& t : r.records)
            c.doubles.insert(c.doubles.end(), t.values.begin(), t.values.end());
    }
    nlohmann::json noise = nullptr;
    if (j.haveNoiseFloor) {
        noise = c.doubles.size();
        c.doubles.insert(c.doubles.end(), j.noiseFloor.begin(), j.noiseFloor.end());
    }
    c.state = {{"metrics", kMetricCount}, {"runs", runs}, {"noise_floor", noise}};
    return c;
}

StudyJournal journalFromCheckpoint(const Checkpoint& c, const std::string& path) {
    const detail::JsonView state(c.state, path, "/state");
    state.onlyKeys({"metrics", "runs", "noise_floor"});
    state.at("metrics", "the number of metrics per trial").integer(kMetricCount, kMetricCount);
    const long long n = static_cast<long long>(c.doubles.size());
    // values [offset, offset + count) must lie in the payload.
    auto slice = [&](const detail::JsonView& v, long long count) {
        const long long offset = v.integer(0, n);
        if (offset + count > n) v.fail("expected an offset whose values lie in the payload");
        return offset;
    };
    StudyJournal j;
    const detail::JsonView runs = state.at("runs", "an array of runs");
    if (!runs.json().is_array()) runs.fail("expected an array of runs");
    for (std::size_t k = 0; k < runs.json().size(); ++k) {
        const detail::JsonView r = runs.at(k);
        r.onlyKeys({"precision_mm", "first", "region", "trials", "offset"});
        StudyJournal::Run run;
        run.precisionMm = r.at("precision_mm").number(0, 1e3, "a precision in mm");
        run.first = static_cast<int>(r.at("first").integer(0, 1000000));
        const detail::JsonView reg = r.at("region", "[i0, i1, j0, j1]");
        if (!reg.json().is_array() || reg.json().size() != 4) reg.fail("expected [i0, i1, j0, j1]");
        run.i0 = static_cast<int>(reg.at(std::size_t{0}).integer(0, 1024));
        run.i1 = static_cast<int>(reg.at(std::size_t{1}).integer(0, 1024));
        run.j0 = static_cast<int>(reg.at(std::size_t{2}).integer(0, 1024));
        run.j1 = static_cast<int>(reg.at(std::size_t{3}).integer(0, 1024));
        const long long trials = r.at("trials").integer(0, kMaxStudyRenders);
        const long long offset = slice(r.at("offset"), trials * kMetricCount);
        run.records.resize(std::size_t(trials));
        for (long long t = 0; t < trials; ++t) {
            TrialRecord& rec = run.records[std::size_t(t)];
            rec.trial = run.first + static_cast<int>(t);
            std::memcpy(rec.values.data(), c.doubles.data() + offset + t * kMetricCount,
                        sizeof(double) * kMetricCount);
        }
        j.runs.push_back(std::move(run));
    }
    const detail::JsonView noise = state.at("noise_floor", "an offset or null");
    if (!noise.json().is_null()) {
        const long long offset = slice(noise, kMetricCount);
        j.haveNoiseFloor = true;
        std::memcpy(j.noiseFloor.data(), c.doubles.data() + offset, sizeof(double) * kMetricCount);
    }
    return j;
}

}  // namespace caustic

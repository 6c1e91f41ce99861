#include "caustic/design.h"

#include <chrono>
#include <cmath>
#include <memory>

#include "caustic/error.h"
#include "caustic/json_view.h"
#include "caustic/objective.h"
#include "caustic/preconditioner.h"

namespace caustic {

using detail::JsonView;

namespace {

double optionalNumber(const JsonView& o, const char* key, double fallback, double lo, double hi,
                      const char* what) {
    return o.has(key) ? o.at(key).number(lo, hi, what) : fallback;
}

nlohmann::json nullIfNan(double v) {
    return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v);
}

}  // namespace

DesignConfig parseDesignConfig(const nlohmann::json& sceneJson, const std::string& path) {
    DesignConfig c;
    if (!sceneJson.is_object() || !sceneJson.contains("optimizer")) return c;
    const JsonView o(sceneJson.at("optimizer"), path, "/optimizer");
    o.requireObject();
    const std::string method =
        o.has("method") ? o.at("method").oneOf({"spsa", "annealing"}) : "spsa";
    const double inf = std::numeric_limits<double>::infinity();
    if (method == "spsa") {
        c.method = OptimizerMethod::Spsa;
        o.onlyKeys({"method",
                    "iterations",
                    "seed",
                    "a",
                    "c",
                    "A",
                    "alpha",
                    "gamma",
                    "q",
                    "step_mm",
                    "calibration_directions",
                    "blocking_tolerance",
                    "report_every",
                    "restart_mse",
                    "max_restarts",
                    "height_bounds_mm",
                    "multiresolution",
                    "diagonal_scaling",
                    "resample",
                    "preconditioner",
                    "fix_mean_height"});
        SpsaSettings& s = c.spsa;
        if (o.has("iterations"))
            s.iterations = static_cast<int>(o.at("iterations").integer(1, 1000000000));
        if (o.has("seed"))
            s.seed = static_cast<std::uint32_t>(o.at("seed").integer(0, 0xFFFFFFFFll));
        if (o.has("a")) s.a = o.at("a").positive("a gain a > 0 (mm per unit gradient)");
        if (o.has("c")) s.c = o.at("c").positive("a probe size c > 0 in mm");
        s.A = optionalNumber(o, "A", s.A, 0, inf, "a stability constant A >= 0");
        s.alpha = optionalNumber(o, "alpha", s.alpha, 0, 2, "an exponent alpha in [0, 2]");
        s.gamma = optionalNumber(o, "gamma", s.gamma, 0, 1, "an exponent gamma in [0, 1]");
        if (o.has("q")) s.q = static_cast<int>(o.at("q").integer(1, 4096));
        if (o.has("step_mm")) s.stepMm = o.at("step_mm").positive("a first step in mm > 0");
        if (o.has("calibration_directions"))
            s.calibrationDirections =
                static_cast<int>(o.at("calibration_directions").integer(1, 4096));
        s.blockingTolerance = optionalNumber(o, "blocking_tolerance", s.blockingTolerance, 0, inf,
                                             "a relative tolerance >= 0 (0: no blocking)");
        if (o.has("report_every"))
            s.reportEvery = static_cast<int>(o.at("report_every").integer(1, 1000000000));
        s.restartMse =
            optionalNumber(o, "restart_mse", s.restartMse, 0, inf, "an MSE >= 0 (0: no restarts)");
        if (o.has("resample")) s.resample = o.at("resample").boolean();
        if (o.has("max_restarts"))
            s.maxRestarts = static_cast<int>(o.at("max_restarts").integer(0, 100));
        if (o.has("height_bounds_mm")) {
            const auto r = o.at("height_bounds_mm").range();
            s.heightLoMm = r.first;
            s.heightHiMm = r.second;
        }
    } else {
        c.method = OptimizerMethod::Annealing;
        o.onlyKeys({"method", "iterations", "seed", "t0", "initial_acceptance",
                    "final_temperature_ratio", "step_mm", "calibration_moves", "report_every",
                    "height_bounds_mm", "multiresolution", "diagonal_scaling", "fix_mean_height"});
        AnnealingSettings& s = c.annealing;
        if (o.has("iterations"))
            s.iterations = static_cast<int>(o.at("iterations").integer(1, 1000000000));
        if (o.has("seed"))
            s.seed = static_cast<std::uint32_t>(o.at("seed").integer(0, 0xFFFFFFFFll));
        if (o.has("t0")) s.t0 = o.at("t0").positive("an initial temperature > 0 (objective units)");
        if (o.has("initial_acceptance")) {
            const JsonView v = o.at("initial_acceptance");
            s.initialAcceptance = v.number(0, 1, "an acceptance probability in (0, 1)");
            if (!(s.initialAcceptance > 0 && s.initialAcceptance < 1))
                v.fail("expected an acceptance probability in (0, 1), got " + v.describe());
        }
        if (o.has("final_temperature_ratio")) {
            const JsonView v = o.at("final_temperature_ratio");
            s.finalTemperatureRatio = v.number(0, 1, "a ratio in (0, 1]");
            if (!(s.finalTemperatureRatio > 0)) v.fail("expected a ratio in (0, 1], got 0");
        }
        if (o.has("step_mm")) s.stepMm = o.at("step_mm").positive("a step in mm > 0");
        if (o.has("calibration_moves"))
            s.calibrationMoves = static_cast<int>(o.at("calibration_moves").integer(1, 4096));
        if (o.has("report_every"))
            s.reportEvery = static_cast<int>(o.at("report_every").integer(1, 1000000000));
        if (o.has("height_bounds_mm")) {
            const auto r = o.at("height_bounds_mm").range();
            s.heightLoMm = r.first;
            s.heightHiMm = r.second;
        }
    }
    if (o.has("fix_mean_height")) c.fixMeanHeight = o.at("fix_mean_height").boolean();
    if (o.has("preconditioner")) {
        const JsonView p = o.at("preconditioner");
        p.onlyKeys({"type", "refresh_every", "regularization", "probe_mm"});
        p.at("type", "\"gauss-newton\"").oneOf({"gauss-newton"});
        c.preconditioner.enabled = true;
        if (p.has("refresh_every"))
            c.preconditioner.refreshEvery =
                static_cast<int>(p.at("refresh_every").integer(0, 1000000000));
        if (p.has("regularization"))
            c.preconditioner.regularization =
                p.at("regularization").number(0, 1, "a relative regularization in [0, 1]");
        if (p.has("probe_mm"))
            c.preconditioner.probeMm = p.at("probe_mm").positive("a probe in mm > 0");
        if (c.spsa.restartMse > 0)
            p.fail(
                "expected no preconditioner together with restart_mse (restarts start from the "
                "beginning)");
    }
    if (o.has("diagonal_scaling")) {
        const JsonView d = o.at("diagonal_scaling");
        d.onlyKeys({"max_scale"});
        c.diagonalMaxScale =
            d.has("max_scale") ? d.at("max_scale").number(1, 1e6, "a cap >= 1") : 30.0;
    }
    if (o.has("multiresolution")) {
        const JsonView m = o.at("multiresolution");
        if (!m.json().is_array())
            m.fail("expected an array of {\"grid\": m, \"weight\": w} levels, got " + m.describe());
        for (std::size_t i = 0; i < m.json().size(); ++i) {
            const JsonView l = m.at(i);
            l.onlyKeys({"grid", "weight"});
            MultiresLevel level;
            level.grid =
                static_cast<int>(l.at("grid", "coarse values per axis >= 2").integer(2, 1024));
            level.weight = l.at("weight", "a weight > 0").positive("a weight > 0");
            c.multires.push_back(level);
        }
        const bool box = c.method == OptimizerMethod::Spsa
                             ? c.spsa.heightLoMm < c.spsa.heightHiMm
                             : c.annealing.heightLoMm < c.annealing.heightHiMm;
        if (c.preconditioner.enabled && !c.multires.empty())
            m.fail("expected either multiresolution levels or a preconditioner, not both");
        if (box && !c.multires.empty())
            o.at("height_bounds_mm")
                .fail("expected no height bounds together with multiresolution levels");
    }
    return c;
}

nlohmann::json designConfigToJson(const DesignConfig& c) {
    nlohmann::json j;
    if (c.method == OptimizerMethod::Spsa) {
        const SpsaSettings& s = c.spsa;
        j = {{"method", "spsa"},
             {"iterations", s.iterations},
             {"seed", s.seed},
             {"a", nullIfNan(s.a)},
             {"c", nullIfNan(s.c)},
             {"A", nullIfNan(s.A)},
             {"alpha", s.alpha},
             {"gamma", s.gamma},
             {"q", s.q},
             {"step_mm", nullIfNan(s.stepMm)},
             {"calibration_directions", s.calibrationDirections},
             {"blocking_tolerance", s.blockingTolerance},
             {"report_every", s.reportEvery},
             {"restart_mse", s.restartMse},
             {"max_restarts", s.maxRestarts},
             {"resample", s.resample}};
        if (s.heightLoMm < s.heightHiMm) j["height_bounds_mm"] = {s.heightLoMm, s.heightHiMm};
    } else {
        const AnnealingSettings& s = c.annealing;
        j = {{"method", "annealing"},
             {"iterations", s.iterations},
             {"seed", s.seed},
             {"t0", nullIfNan(s.t0)},
             {"initial_acceptance", s.initialAcceptance},
             {"final_temperature_ratio", s.finalTemperatureRatio},
             {"step_mm", nullIfNan(s.stepMm)},
             {"calibration_moves", s.calibrationMoves},
             {"report_every", s.reportEvery}};
        if (s.heightLoMm < s.heightHiMm) j["height_bounds_mm"] = {s.heightLoMm, s.heightHiMm};
    }
    if (c.diagonalMaxScale > 0) j["diagonal_scaling"] = {{"max_scale", c.diagonalMaxScale}};
    if (c.fixMeanHeight) j["fix_mean_height"] = true;
    if (c.preconditioner.enabled)
        j["preconditioner"] = {{"type", "gauss-newton"},
                               {"refresh_every", c.preconditioner.refreshEvery},
                               {"regularization", c.preconditioner.regularization},
                               {"probe_mm", nullIfNan(c.preconditioner.probeMm)}};
    if (!c.multires.empty()) {
        j["multiresolution"] = nlohmann::json::array();
        for (const MultiresLevel& l : c.multires)
            j["multiresolution"].push_back({{"grid", l.grid}, {"weight", l.weight}});
    }
    return j;
}

DesignOutcome runDesign(const Scene& scene, const BSplineSurface& initial,
                        const Image& relativeTarget, Renderer& renderer, const DesignConfig& config,
                        const OptimizerCallbacks& callbacks) {
    DesignOutcome out;
    const std::int64_t pixels = scene.receiver.pixelCount();
    CAUSTIC_CHECK_EQ(relativeTarget.size(), pixels);
    // Front ends read targets through target_io, which refuses these; a target handed over in
    // memory gets the same answer instead of NaN heights.
    double targetSum = 0;
    for (std::int64_t i = 0; i < pixels; ++i) {
        const double v = relativeTarget.pixels[i];
        if (!std::isfinite(v) || v < 0)
            throw InputError(scene.path, "/target/image",
                             "expected finite, non-negative target values, got " +
                                 std::to_string(v) + " at pixel (" +
                                 std::to_string(i % relativeTarget.width) + ", " +
                                 std::to_string(i / relativeTarget.width) + ")");
        targetSum += v;
    }
    if (!(targetSum > 0))
        throw InputError(scene.path, "/target/image",
                         "expected a target with some light in it, got an all-zero image");

    // A relative target carries the flux the starting surface sends onto the receiver; an
    // irradiance target (a rendered caustic, "values": "irradiance") is used as it is: the
    // flux of the start can differ from the wanted one (light leaving the receiver, the
    // aperture's solid angle at other heights), and scaling would move the optimum.
    std::vector<double> img(pixels);
    renderer.render(initial.heightsMm().data(), 1, img.data());
    double sum = 0;
    for (double v : img) sum += v;
    if (!(sum > 0))
        throw InputError(scene.path, "/receiver",
                         "expected a receiver that light reaches from the starting surface");
    if (scene.target.irradiance) {
        out.target = relativeTarget;
        out.targetFluxW = relativeTarget.sum() * scene.receiver.pixelAreaMm2();
    } else {
        out.targetFluxW = sum * scene.receiver.pixelAreaMm2();
        out.target =
            scaleTargetToFlux(relativeTarget, out.targetFluxW, scene.receiver.pixelAreaMm2());
    }

    Objective f(renderer, out.target);
    const std::vector<double>& theta0 = initial.heightsMm();
    out.initialMse = f.evaluate(theta0);
    const double pitch = std::min(initial.grid().hxMm, initial.grid().hyMm);

    // The optimizer works on coordinates u (multires.h, preconditioner.h) with u = 0 at the
    // heights `base`; without a parametrization u is the heights themselves. Settings in mm
    // (probe c, first step) are converted with the parametrization's typical gain.
    const auto clock0 = std::chrono::steady_clock::now();
    std::int64_t preconditionerRenders = 0;
    std::vector<double> base = theta0;
    std::unique_ptr<Parametrization> param;
    nlohmann::json preconditionerLog = nlohmann::json::array();
    auto makeParam = [&](const std::vector<double>& at) {
        if (config.preconditioner.enabled) {
            GaussNewtonInfo info;
            const double h = std::isnan(config.preconditioner.probeMm)
                                 ? 1e-3 * pitch
                                 : config.preconditioner.probeMm;
            param = std::make_unique<DenseParametrization>(gaussNewtonPreconditioner(
                renderer, at, h, config.preconditioner.regularization, &info));
            preconditionerRenders += info.renders;
            preconditionerLog.push_back({{"lambda_min", info.lambdaMin},
                                         {"lambda_max", info.lambdaMax},
                                         {"condition_number", info.conditionNumber},
                                         {"renders", info.renders},
                                         {"gram_seconds", info.gramSeconds},
                                         {"solve_seconds", info.solveSeconds}});
        } else if (!config.multires.empty() || config.diagonalMaxScale > 0) {
            std::vector<double> scales;
            if (config.diagonalMaxScale > 0)
                out.scales = scales = diagonalScales(f, at, 1e-2 * pitch, config.diagonalMaxScale);
            param = std::make_unique<MultiresParametrization>(initial.nx(), initial.ny(),
                                                              config.multires, scales);
        } else {
            param.reset();
        }
        if (config.fixMeanHeight)
            param = std::make_unique<MeanPreservingParametrization>(initial.nx(), initial.ny(),
                                                                    std::move(param));
        base = at;
    };
    auto toHeights = [&](const std::vector<double>& u) {
        return param ? param->apply(base, u) : u;
    };
    double bestSoFar = out.initialMse;
    OptimizerCallbacks cb = callbacks;
    cb.progress = [&](const ProgressRecord& r0, const std::vector<double>& u) {
        ProgressRecord r = r0;
        r.evaluations = f.evaluations() + preconditionerRenders;
        r.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - clock0).count();
        bestSoFar = std::min(bestSoFar, r.bestMse);
        r.bestMse = bestSoFar;
        out.records.push_back(r);
        if (callbacks.progress) callbacks.progress(r, toHeights(u));
    };

    makeParam(theta0);
    const double gain = param ? param->typicalGain() : 1.0;
    if (config.method == OptimizerMethod::Spsa) {
        SpsaSettings s = config.spsa;
        if (!std::isnan(s.c)) s.c /= gain;
        if (!std::isnan(s.stepMm)) s.stepMm /= gain;
        const int total = s.iterations;
        const int phase = config.preconditioner.enabled && config.preconditioner.refreshEvery > 0
                              ? config.preconditioner.refreshEvery
                              : total;
        SpsaCalibration cal;
        OptimizerResult all;
        all.bestHeights = theta0;
        all.bestMse = out.initialMse;
        for (int done = 0; done < total && !all.cancelled;) {
            if (done > 0) makeParam(all.finalHeights);
            std::unique_ptr<ReparametrizedFunction> g;
            if (param) g = std::make_unique<ReparametrizedFunction>(f, *param, base);
            BatchFunction& fn = param ? static_cast<BatchFunction&>(*g) : f;
            const std::vector<double> start =
                param ? std::vector<double>(param->dimension(), 0.0) : base;
            if (done == 0) {
                cal = SpsaOptimizer(s).calibrate(fn, start, pitch / gain);
                out.calibration = {{"a", cal.a},
                                   {"c", cal.c},
                                   {"A", cal.A},
                                   {"a_calibrated", cal.calibratedA},
                                   {"c_calibrated", cal.calibratedC},
                                   {"noise_std", cal.noiseStd},
                                   {"mean_abs_gradient", cal.meanAbsGradient},
                                   {"step", cal.stepMm},
                                   {"parameter_gain", gain},
                                   {"evaluations", cal.evaluations}};
            }
            SpsaSettings ps = s;
            ps.iterations = std::min(phase, total - done);
            const OptimizerResult r = SpsaOptimizer(ps).run(
                fn, start, SpsaGains{cal.a, cal.c, cal.A, s.alpha, s.gamma}, cb, done);
            const std::vector<double> bestH = toHeights(r.bestHeights);
            if (r.bestMse < all.bestMse) {
                all.bestMse = r.bestMse;
                all.bestHeights = bestH;
            }
            all.finalHeights = toHeights(r.finalHeights);
            all.finalMse = r.finalMse;
            all.iterations += r.iterations;
            all.runs = std::max(all.runs, r.runs);
            all.cancelled = r.cancelled;
            done += ps.iterations;
        }
        all.stopReason = all.cancelled ? "cancelled" : "iterations";
        all.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - clock0).count();
        out.result = all;
    } else {
        std::unique_ptr<ReparametrizedFunction> g;
        if (param) g = std::make_unique<ReparametrizedFunction>(f, *param, base);
        BatchFunction& fn = param ? static_cast<BatchFunction&>(*g) : f;
        const std::vector<double> start =
            param ? std::vector<double>(param->dimension(), 0.0) : base;
        AnnealingSettings s = config.annealing;
        if (!std::isnan(s.stepMm)) s.stepMm /= gain;
        AnnealingOptimizer opt(s);
        const AnnealingCalibration cal = opt.calibrate(fn, start, pitch / gain);
        out.calibration = {{"t0", cal.t0},           {"t0_calibrated", cal.calibratedT0},
                           {"step", cal.stepMm},     {"mean_uphill", cal.meanUphill},
                           {"parameter_gain", gain}, {"evaluations", cal.evaluations}};
        out.result = opt.run(fn, start, cal, cb);
        out.result.bestHeights = toHeights(out.result.bestHeights);
        out.result.finalHeights = toHeights(out.result.finalHeights);
    }
    if (config.preconditioner.enabled) out.calibration["preconditioner"] = preconditionerLog;
    // Everything but the starting render that scales the target: calibration, preconditioner.
    out.result.evaluations = f.evaluations() + preconditionerRenders;
    out.best =
        BSplineSurface(initial.aperture(), initial.nx(), initial.ny(), out.result.bestHeights);
    return out;
}

}  // namespace caustic

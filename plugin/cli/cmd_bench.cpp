// caustic bench [--backend cpu|cuda|auto|all] [--config water,reflector]
//               [--surface bspline,mesh,facets] [--batch 1,2,64,512]
//               [--min-time S] [--max-call S] [--json FILE]
// Evaluations and samples per second of the benchmark configurations (bench/bench_scenes.h)
// per backend and batch size, through the Renderer interface (heights and mse cross the host
// boundary every call) and, on a GPU, device-side (the launch sequence replayed as a graph);
// then the cost of one SPSA iteration per backend and configuration, and the gradient methods'
// costs (the MSE's gradient, J v, J^T w) against a render with the bilinear splat.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "bench_scenes.h"
#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/design/backend.h"
#include "caustic/optimize/image_fit.h"
#include "cli_common.h"
#include "commands.h"
#include "number_checks.h"

namespace caustic::cli {

namespace {

struct BenchArgs {
    std::string backend = "auto";
    std::vector<std::string> configs{"water", "reflector"};
    std::vector<std::string> surfaces{"bspline"};
    std::vector<int> batches{1, 2, 64, 512};
    double minSeconds = 0.5;
    double maxCallSeconds = 20.0;
    int threads = 0;
    std::string json;
};

struct Config {
    std::string name;
    Scene scene;
    double amplitudeMm;
};

// The configuration's scene with its surface as `kind` (surface.h) over the same patches: a
// mesh of nx - 2 vertices or nx - 3 facets per axis in place of nx control points.
Config makeConfig(const std::string& name, const std::string& kind) {
    Config c = name == "water" ? Config{name, bench::waterScene(), 0.5}
                               : Config{name, bench::reflectorScene(), 0.05};
    SurfaceSpec& s = c.scene.surface;
    if (kind == "mesh") {
        s.kind = SurfaceKind::Mesh;
        s.nx -= 2;
        s.ny -= 2;
    } else if (kind == "facets") {
        s.kind = SurfaceKind::Facets;
        s.nx -= 3;
        s.ny -= 3;
    }
    if (kind != "bspline") c.name += "/" + kind;
    return c;
}

std::string cpuModel() {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    return "unknown CPU";
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

// Median seconds of f() over at least 3 calls and minSeconds (after a warm-up call).
template <class F>
double timeCalls(F&& f, double minSeconds) {
    f();
    std::vector<double> times;
    double total = 0;
    while (times.size() < 3 || total < minSeconds) {
        const auto t0 = std::chrono::steady_clock::now();
        f();
        const double t =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        times.push_back(t);
        total += t;
    }
    return median(times);
}

// The gradient methods' costs against a render of the same scene with the bilinear splat
// (the derivatives need it): the render, the MSE with its gradient (a render and an adjoint
// pass), J v and J^T w (renderer.h).
nlohmann::json benchDerivatives(const Config& c, Backend backend, const BackendOptions& bo,
                                double minSeconds) {
    Scene scene = c.scene;
    scene.render.splat = SplatKind::Bilinear;
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    const Surface ref = bench::wavySurface(scene, c.amplitudeMm, 7);
    const Surface at = bench::wavySurface(scene, c.amplitudeMm, 1000u);
    auto r = makeRenderer(scene, ref.grid(), rs, backend, bo);
    Image target(scene.receiver.width, scene.receiver.height);
    r->render(ref.heightsMm().data(), 1, target.pixels.data());
    ImageFit fit(*r, target);
    const std::size_t p = at.heightsMm().size();
    std::vector<double> image(target.pixels.size()), grad(p), v(p, 1e-3), jv(image.size());
    const double* h = at.heightsMm().data();
    const double render = timeCalls([&] { r->render(h, 1, image.data()); }, minSeconds);
    const double gradient = timeCalls([&] { fit.valueAndGradient(h, grad.data()); }, minSeconds);
    const double tangent =
        timeCalls([&] { r->jacobianVector(h, v.data(), jv.data()); }, minSeconds);
    const double adjoint = timeCalls(
        [&] { r->jacobianTransposeVector(h, target.pixels.data(), grad.data()); }, minSeconds);
    return {{"backend", r->name()},
            {"config", c.name},
            {"splat", "bilinear"},
            {"render_ms", 1e3 * render},
            {"value_and_gradient_ms", 1e3 * gradient},
            {"jacobian_vector_ms", 1e3 * tangent},
            {"jacobian_transpose_vector_ms", 1e3 * adjoint},
            {"gradient_in_renders", gradient / render},
            {"jacobian_vector_in_renders", tangent / render},
            {"jacobian_transpose_vector_in_renders", adjoint / render}};
}

void runBench(const BenchArgs& a) {
    if (!a.json.empty()) checkWritable(a.json);
    std::vector<Backend> backends;
    if (a.backend == "all") {
        backends.push_back(Backend::Cpu);
        if (cudaBackendUsable()) backends.push_back(Backend::Cuda);
    } else {
        backends.push_back(resolveBackend(parseBackend(a.backend)));
    }
    std::vector<int> batches = a.batches;
    std::sort(batches.begin(), batches.end());

    nlohmann::json out;
    out["cpu"] = {{"model", cpuModel()}, {"hardware_threads", std::thread::hardware_concurrency()}};
    out["gpu"] = cudaDeviceDescription();
    out["results"] = nlohmann::json::array();
    out["spsa"] = nlohmann::json::array();
    out["derivatives"] = nlohmann::json::array();
    std::printf("cpu: %s (%u threads)\ngpu: %s\n", cpuModel().c_str(),
                std::thread::hardware_concurrency(), cudaDeviceDescription().c_str());
    std::printf("%-8s %-10s %6s %14s %12s %14s %14s\n", "backend", "config", "batch",
                "us/eval(call)", "evals/s", "samples/s", "us/eval(dev)");

    for (Backend backend : backends) {
        for (const std::string& config : a.configs)
            for (const std::string& kind : a.surfaces) {
                const Config c = makeConfig(config, kind);
                const std::string& cname = c.name;
                const RenderSettings rs = RenderSettings::fromScene(c.scene.render);
                const Surface ref = bench::wavySurface(c.scene, c.amplitudeMm, 7);
                BackendOptions bo;
                bo.cpuThreads = a.threads;
                auto renderer = makeRenderer(c.scene, ref.grid(), rs, backend, bo);
                const std::int64_t px = c.scene.receiver.pixelCount();
                std::vector<double> target(px);
                renderer->render(ref.heightsMm().data(), 1, target.data());
                double lastPerEval = 0;  // seconds per evaluation at the previous batch size
                for (int batch : batches) {
                    if (lastPerEval * batch > a.maxCallSeconds) {
                        std::printf("%-8s %-10s %6d   skipped: one call would take ~%.0f s\n",
                                    renderer->name().c_str(), cname.c_str(), batch,
                                    lastPerEval * batch);
                        continue;
                    }
                    std::vector<double> heights;
                    for (int b = 0; b < batch; ++b) {
                        const Surface s = bench::wavySurface(c.scene, c.amplitudeMm,
                                                             1000u + static_cast<unsigned>(b));
                        heights.insert(heights.end(), s.heightsMm().begin(), s.heightsMm().end());
                    }
                    std::vector<double> mse(batch);
                    renderer->mse(heights.data(), batch, target.data(), mse.data());  // warm-up
                    std::vector<double> times;
                    double total = 0;
                    while (times.size() < 3 || total < a.minSeconds) {
                        const auto t0 = std::chrono::steady_clock::now();
                        renderer->mse(heights.data(), batch, target.data(), mse.data());
                        const double t =
                            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                                .count();
                        times.push_back(t);
                        total += t;
                        if (t > a.maxCallSeconds) break;
                    }
                    const double perCall = median(times);
                    lastPerEval = perCall / batch;
                    const double dev = deviceMseSeconds(*renderer, heights.data(), batch,
                                                        target.data(), a.minSeconds);
                    const double evalsPerS = batch / perCall;
                    const double samplesPerS = evalsPerS * double(renderer->samplesPerEvaluation());
                    nlohmann::json r = {
                        {"backend", renderer->name()},
                        {"config", cname},
                        {"batch", batch},
                        {"samples_per_evaluation", renderer->samplesPerEvaluation()},
                        {"calls", times.size()},
                        {"seconds_per_call_median", perCall},
                        {"us_per_evaluation", 1e6 * perCall / batch},
                        {"evaluations_per_s", evalsPerS},
                        {"samples_per_s", samplesPerS}};
                    char devText[32] = "-";
                    if (dev > 0) {
                        r["device_seconds_per_batch"] = dev;
                        r["device_us_per_evaluation"] = 1e6 * dev / batch;
                        r["device_samples_per_s"] =
                            double(batch) * double(renderer->samplesPerEvaluation()) / dev;
                        std::snprintf(devText, sizeof devText, "%.3f", 1e6 * dev / batch);
                    }
                    const std::string launch = traceLaunchSummary(*renderer, batch);
                    if (!launch.empty()) r["launch"] = launch;
                    out["results"].push_back(r);
                    std::printf("%-8s %-10s %6d %14.3f %12.4g %14.4g %14s\n",
                                renderer->name().c_str(), cname.c_str(), batch,
                                1e6 * perCall / batch, evalsPerS, samplesPerS, devText);
                    if (!launch.empty()) std::printf("         launch: %s\n", launch.c_str());
                    std::fflush(stdout);
                }
                // One SPSA iteration (q = 1: two evaluations and the update) from the reference.
                // The device loop perturbs a B-spline's control grid only.
                const bool device = renderer->name() == "cuda";
                if (device && kind != "bspline") {
                    std::printf("%-8s %-10s spsa: the device loop takes B-splines only\n",
                                renderer->name().c_str(), cname.c_str());
                } else {
                    const double it = spsaIterationSeconds(*renderer, ref.heightsMm(), target, 1,
                                                           device ? 100 : 20);
                    out["spsa"].push_back({{"backend", renderer->name()},
                                           {"config", cname},
                                           {"q", 1},
                                           {"us_per_iteration", 1e6 * it},
                                           {"iterations_per_s", 1.0 / it},
                                           {"timing", device ? "device loop, CUDA events"
                                                             : "host loop, wall clock"}});
                    std::printf("%-8s %-10s spsa q=1 %14.3f us/iteration (%s)\n",
                                renderer->name().c_str(), cname.c_str(), 1e6 * it,
                                device ? "device loop" : "host loop");
                }
                const nlohmann::json d = benchDerivatives(c, backend, bo, a.minSeconds);
                out["derivatives"].push_back(d);
                std::printf(
                    "%-8s %-10s bilinear: render %.3f ms, MSE and gradient %.3f ms (%.2f renders), "
                    "J v %.3f ms (%.2f), J^T w %.3f ms (%.2f)\n",
                    renderer->name().c_str(), cname.c_str(), d["render_ms"].get<double>(),
                    d["value_and_gradient_ms"].get<double>(),
                    d["gradient_in_renders"].get<double>(), d["jacobian_vector_ms"].get<double>(),
                    d["jacobian_vector_in_renders"].get<double>(),
                    d["jacobian_transpose_vector_ms"].get<double>(),
                    d["jacobian_transpose_vector_in_renders"].get<double>());
                std::fflush(stdout);
            }
    }
    if (!a.json.empty()) {
        writeFileAtomic(a.json, out.dump(2) + "\n");
        std::printf("wrote %s\n", a.json.c_str());
    }
}

}  // namespace

void addBenchCommand(CLI::App& app) {
    auto args = std::make_shared<BenchArgs>();
    CLI::App* cmd = app.add_subcommand(
        "bench", "evaluations/s and samples/s of the water and reflector configurations");
    cmd->add_option("--backend", args->backend, "cpu, cuda, auto (CUDA when present) or all")
        ->check(CLI::IsMember({"cpu", "cuda", "auto", "all"}));
    cmd->add_option("--config", args->configs, "water, reflector (default: both)")
        ->delimiter(',')
        ->check(CLI::IsMember({"water", "reflector"}));
    cmd->add_option("--surface", args->surfaces,
                    "bspline, mesh, facets: the configurations' surface over the same patches "
                    "(default: bspline)")
        ->delimiter(',')
        ->check(CLI::IsMember({"bspline", "mesh", "facets"}));
    cmd->add_option("--batch", args->batches, "batch sizes (default: 1,2,64,512)")
        ->delimiter(',')
        ->check(wholeNumber(1, 65535));
    cmd->add_option("--min-time", args->minSeconds, "seconds to time each case (default 0.5)")
        ->check(realNumber(0, 3600, false, "seconds from 0 to 3600"));
    cmd->add_option("--max-call", args->maxCallSeconds,
                    "skip a batch size whose call would take longer, in s (default 20)")
        ->check(realNumber(0, 1e6, false, "seconds from 0 to 1000000"));
    cmd->add_option("--threads", args->threads, "CPU threads (default: all cores)")
        ->check(wholeNumber(1, 4096));
    cmd->add_option("--json", args->json, "also write the results as JSON to this file");
    cmd->callback([args] { runBench(*args); });
}

}  // namespace caustic::cli

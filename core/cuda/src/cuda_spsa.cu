#include <chrono>
#include <deque>
#include <map>

#include "caustic/cuda_spsa.h"
#include "graph_timing.h"
#include "renderer_impl.cuh"

namespace caustic {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

namespace cuda {
// The candidates of iteration *iteration from theta (the first iteration of a run).
__global__ void spsaCandidates(const SpsaStepLaunch s) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= s.controls) return;
    const int k = *s.iteration;
    writeSpsaCandidates(s, k, s.ckByIteration[k], i, s.theta[i]);
}
}  // namespace cuda

bool CudaSpsa::supports(const SpsaSettings& s) {
    return !(s.blockingTolerance > 0) && !s.divergenceGuard && !s.resample && s.q >= 1 &&
           s.q <= cuda::kMaxSpsaQ;
}

struct CudaSpsa::State {
    CudaRenderer& renderer;
    CudaRenderer::Impl& m;
    std::vector<double> target;
    SpsaSettings s;
    int p = 0, q = 1;

    double* dTheta = nullptr;
    double* dTheta0 = nullptr;    // for timeIterations' resets
    double* dSnapshot = nullptr;  // theta at the report iteration of the last graph
    double* dY = nullptr;         // 2q + 1 objective values of the current iteration
    double* dBatch = nullptr;     // (2q + 1) * p: the candidates of the current iteration
    double* dAk = nullptr;
    double* dCk = nullptr;
    int gainsCapacity = 0;
    int* dIteration = nullptr;
    // Two slots of pinned memory for progress read one graph behind.
    double* hSnapshot[2] = {nullptr, nullptr};
    double* hY[2] = {nullptr, nullptr};
    cudaEvent_t ready[2] = {nullptr, nullptr};

    std::map<int, cudaGraphExec_t> graphs;  // by 2 * length + report, for the current seed
    std::uint32_t graphSeed = 0;
    int hFirst = 0;  // source of the first iteration's index (stays alive until synchronised)
    int graphGeneration = -1;  // the renderer's buffer generation the graphs were captured with

    State(CudaRenderer& r, const std::vector<double>& t, const SpsaSettings& settings)
        : renderer(r), m(*r.impl_), target(t), s(settings) {
        CAUSTIC_CHECK(supports(s));
        // The loop perturbs the heights on the device as the kernels read them: a B-spline's
        // control grid is its window grid, a mesh's or a facet grid's is not.
        CAUSTIC_CHECK(m.grid.kind == SurfaceKind::BSpline);
        CAUSTIC_CHECK_EQ(static_cast<std::int64_t>(target.size()), m.pixels);
        p = m.controls;
        q = s.q;
        CUDA_CHECK(cudaSetDevice(m.options.device));
        m.reserve(2 * q + 1);
        m.setTarget(target.data());
        cuda::deviceAlloc(&dTheta, p);
        cuda::deviceAlloc(&dTheta0, p);
        cuda::deviceAlloc(&dSnapshot, p);
        cuda::deviceAlloc(&dY, 2 * q + 1);
        cuda::deviceAlloc(&dBatch, std::size_t(2 * q + 1) * p);
        cuda::deviceAlloc(&dIteration, 1);
        CUDA_CHECK(cudaStreamSynchronize(m.stream));
        for (int i = 0; i < 2; ++i) {
            CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&hSnapshot[i]), p * sizeof(double)));
            CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&hY[i]), sizeof(double)));
            CUDA_CHECK(cudaEventCreateWithFlags(&ready[i], cudaEventDisableTiming));
        }
    }

    ~State() {
        cudaStreamSynchronize(m.stream);
        clearGraphs();
        cuda::deviceFree(dTheta);
        cuda::deviceFree(dTheta0);
        cuda::deviceFree(dSnapshot);
        cuda::deviceFree(dY);
        cuda::deviceFree(dBatch);
        cuda::deviceFree(dAk);
        cuda::deviceFree(dCk);
        cuda::deviceFree(dIteration);
        for (int i = 0; i < 2; ++i) {
            if (hSnapshot[i]) cudaFreeHost(hSnapshot[i]);
            if (hY[i]) cudaFreeHost(hY[i]);
            if (ready[i]) cudaEventDestroy(ready[i]);
        }
    }

    void clearGraphs() {
        for (auto& [len, exec] : graphs) cudaGraphExecDestroy(exec);
        graphs.clear();
    }

    // a_k and c_k for k <= n, computed on the host exactly as the CPU loop computes them.
    void uploadGains(const SpsaGains& g, int n) {
        std::vector<double> ak(n + 1), ck(n + 1);
        for (int k = 0; k <= n; ++k) {
            ak[k] = g.ak(k);
            ck[k] = g.ck(k);
        }
        CUDA_CHECK(cudaStreamSynchronize(m.stream));
        if (n + 1 > gainsCapacity) {
            cuda::deviceFree(dAk);
            cuda::deviceFree(dCk);
            cuda::deviceAlloc(&dAk, n + 1);
            cuda::deviceAlloc(&dCk, n + 1);
            gainsCapacity = n + 1;
        }
        CUDA_CHECK(cudaMemcpyAsync(dAk, ak.data(), (n + 1) * sizeof(double), cudaMemcpyHostToDevice,
                                   m.stream));
        CUDA_CHECK(cudaMemcpyAsync(dCk, ck.data(), (n + 1) * sizeof(double), cudaMemcpyHostToDevice,
                                   m.stream));
        CUDA_CHECK(cudaStreamSynchronize(m.stream));  // ak, ck are about to go out of scope
        clearGraphs();                                // graphs hold the gain pointers
    }

    // theta, k = 0 and the first candidates of a run with this seed.
    void start(const std::vector<double>& theta, std::uint32_t seed, int firstIteration) {
        CUDA_CHECK(cudaMemcpyAsync(dTheta, theta.data(), p * sizeof(double), cudaMemcpyHostToDevice,
                                   m.stream));
        hFirst = firstIteration;
        CUDA_CHECK(
            cudaMemcpyAsync(dIteration, &hFirst, sizeof(int), cudaMemcpyHostToDevice, m.stream));
        enqueueFirstCandidates(seed);
        CUDA_CHECK(cudaStreamSynchronize(m.stream));
    }

    cuda::SpsaStepLaunch step(std::uint32_t seed) const {
        cuda::SpsaStepLaunch st{};
        st.theta = dTheta;
        st.batch = dBatch;
        st.akByIteration = dAk;
        st.ckByIteration = dCk;
        st.iteration = dIteration;
        st.snapshot = dSnapshot;
        st.seed = seed;
        st.q = q;
        st.controls = p;
        st.loMm = s.heightLoMm;
        st.hiMm = s.heightHiMm;
        return st;
    }

    // The candidates of iteration *dIteration from theta: the start of a run.
    void enqueueFirstCandidates(std::uint32_t seed) {
        cuda::spsaCandidates<<<(p + 127) / 128, 128, 0, m.stream>>>(step(seed));
        CUDA_CHECK_LAUNCH();
    }

    // One SPSA iteration: its 2q probes (2q + 1 with theta itself on a report iteration),
    // already in dBatch, are scored; the update then writes theta and the next candidates (and
    // on a report iteration theta as it was into dSnapshot: no copy between the kernels).
    void enqueueIteration(std::uint32_t seed, bool report) {
        m.enqueue(dBatch, 2 * q + (report ? 1 : 0), m.dTarget, nullptr, dY, step(seed));
    }

    cudaGraphExec_t capture(int length, bool reportFirst, bool resetFirst, std::uint32_t seed) {
        cudaGraph_t graph = nullptr;
        cudaGraphExec_t exec = nullptr;
        CUDA_CHECK(cudaStreamBeginCapture(m.stream, cudaStreamCaptureModeThreadLocal));
        if (resetFirst) {
            CUDA_CHECK(cudaMemcpyAsync(dTheta, dTheta0, p * sizeof(double),
                                       cudaMemcpyDeviceToDevice, m.stream));
            CUDA_CHECK(cudaMemsetAsync(dIteration, 0, sizeof(int), m.stream));
            enqueueFirstCandidates(seed);
        }
        for (int c = 0; c < length; ++c) enqueueIteration(seed, reportFirst && c == 0);
        CUDA_CHECK(cudaStreamEndCapture(m.stream, &graph));
        CUDA_CHECK(cudaGraphInstantiate(&exec, graph, 0));
        CUDA_CHECK(cudaGraphDestroy(graph));
        return exec;
    }

    // `length` iterations, the first of them a report iteration when `report`.
    cudaGraphExec_t periodGraph(int length, bool report, std::uint32_t seed) {
        if (seed != graphSeed || m.generation != graphGeneration) {
            clearGraphs();
            graphSeed = seed;
            graphGeneration = m.generation;
        }
        const int key = 2 * length + (report ? 1 : 0);
        auto it = graphs.find(key);
        if (it != graphs.end()) return it->second;
        return graphs[key] = capture(length, report, false, seed);
    }

    double evaluateHost(const std::vector<double>& theta) {
        double y = 0;
        renderer.mse(theta.data(), 1, target.data(), &y);
        return y;
    }
};

CudaSpsa::CudaSpsa(CudaRenderer& renderer, const std::vector<double>& targetWPerMm2,
                   const SpsaSettings& settings)
    : st_(std::make_unique<State>(renderer, targetWPerMm2, settings)) {}

CudaSpsa::~CudaSpsa() = default;

OptimizerResult CudaSpsa::run(const std::vector<double>& theta0, const SpsaGains& gains,
                              const OptimizerCallbacks& cb, int firstIteration) {
    State& st = *st_;
    const SpsaSettings& s = st.s;
    CudaRenderer::Impl& m = st.m;
    CAUSTIC_CHECK_EQ(static_cast<int>(theta0.size()), st.p);
    CUDA_CHECK(cudaSetDevice(m.options.device));
    const auto t0 = Clock::now();
    const int q = st.q;
    const int every = std::max(1, s.reportEvery);
    m.reserve(2 * q + 1);
    m.setTarget(st.target.data());  // the renderer may have scored another target meanwhile
    CAUSTIC_CHECK_GE(firstIteration, 0);
    const int kEnd = firstIteration + s.iterations;
    st.uploadGains(gains, kEnd);

    OptimizerResult res;
    std::int64_t evaluations = 0;  // as the CPU loop counts them, the first evaluation included
    res.bestHeights = theta0;
    res.bestMse = st.evaluateHost(theta0);
    evaluations += 1;
    auto consider = [&](const std::vector<double>& th, double mse) {
        if (mse < res.bestMse) {
            res.bestMse = mse;
            res.bestHeights = th;
        }
    };

    struct Pending {
        int slot, k0;
        std::int64_t evaluationsAtReport;
    };
    std::vector<double> snapshot(st.p);
    for (int run = 0;; ++run) {
        const std::uint32_t seed = s.seed + static_cast<std::uint32_t>(run);
        double yCur = res.bestMse;
        if (run > 0) {
            yCur = st.evaluateHost(theta0);
            evaluations += 1;
        }
        st.start(theta0, seed, firstIteration);
        std::deque<Pending> pending;
        int next = 0;  // slot of the next graph
        auto retire = [&]() {
            const Pending pd = pending.front();
            pending.pop_front();
            CUDA_CHECK(cudaEventSynchronize(st.ready[pd.slot]));
            std::copy(st.hSnapshot[pd.slot], st.hSnapshot[pd.slot] + st.p, snapshot.begin());
            yCur = *st.hY[pd.slot];
            consider(snapshot, yCur);
            if (cb.progress) {
                ProgressRecord r{run,
                                 pd.k0,
                                 pd.evaluationsAtReport,
                                 yCur,
                                 res.bestMse,
                                 gains.ak(pd.k0),
                                 gains.ck(pd.k0),
                                 0,
                                 1.0,  // every step is taken (no blocking)
                                 secondsSince(t0)};
                cb.progress(r, snapshot);
            }
        };
        // Graphs run from one report iteration (k % every == 0) to the next; a run that starts
        // in between first runs up to the next report without one.
        int k = firstIteration;
        while (k < kEnd) {
            if (cb.cancelled && cb.cancelled()) {
                res.cancelled = true;
                break;
            }
            const bool report = k % every == 0;
            const int length = std::min(every - k % every, kEnd - k);
            if (report && pending.size() == 2) retire();  // its slot is the one needed now
            const cudaGraphExec_t g = st.periodGraph(length, report, seed);
            CUDA_CHECK(cudaGraphLaunch(g, m.stream));
            if (report) {
                CUDA_CHECK(cudaMemcpyAsync(st.hSnapshot[next], st.dSnapshot, st.p * sizeof(double),
                                           cudaMemcpyDeviceToHost, m.stream));
                CUDA_CHECK(cudaMemcpyAsync(st.hY[next], st.dY + 2 * q, sizeof(double),
                                           cudaMemcpyDeviceToHost, m.stream));
                CUDA_CHECK(cudaEventRecord(st.ready[next], m.stream));
                pending.push_back({next, k, evaluations + 2 * q + 1});
                next ^= 1;
            }
            evaluations += std::int64_t(2 * q) * length + (report ? 1 : 0);
            k += length;
        }
        while (!pending.empty()) retire();
        res.iterations += k - firstIteration;
        // The run's last point, exactly.
        std::vector<double> theta(st.p);
        CUDA_CHECK(cudaMemcpyAsync(theta.data(), st.dTheta, st.p * sizeof(double),
                                   cudaMemcpyDeviceToHost, m.stream));
        CUDA_CHECK(cudaStreamSynchronize(m.stream));
        const double yEnd = st.evaluateHost(theta);
        evaluations += 1;
        consider(theta, yEnd);
        res.finalHeights = theta;
        res.finalMse = yEnd;
        if (cb.progress) {
            ProgressRecord r{run,         k,           evaluations, yEnd, res.bestMse,
                             gains.ak(k), gains.ck(k), 0,           1.0,  secondsSince(t0)};
            cb.progress(r, theta);
        }
        res.runs = run + 1;
        if (res.cancelled) break;
        if (!(s.restartMse > 0 && res.bestMse > s.restartMse && run < s.maxRestarts)) break;
    }
    res.evaluations = evaluations;
    res.seconds = secondsSince(t0);
    res.stopReason = res.cancelled ? "cancelled" : "iterations";
    return res;
}

double CudaSpsa::timeIterations(const std::vector<double>& theta0, const SpsaGains& gains,
                                int iterations, double minSeconds) {
    State& st = *st_;
    CudaRenderer::Impl& m = st.m;
    CAUSTIC_CHECK_EQ(static_cast<int>(theta0.size()), st.p);
    CAUSTIC_CHECK_GE(iterations, 1);
    CUDA_CHECK(cudaSetDevice(m.options.device));
    m.reserve(2 * st.q + 1);
    m.setTarget(st.target.data());
    st.uploadGains(gains, iterations);
    CUDA_CHECK(cudaMemcpyAsync(st.dTheta0, theta0.data(), st.p * sizeof(double),
                               cudaMemcpyHostToDevice, m.stream));
    CUDA_CHECK(cudaStreamSynchronize(m.stream));
    const cudaGraphExec_t exec = st.capture(iterations, false, true, st.s.seed);
    // One replay runs `iterations` iterations; batches of about 10 ms.
    cuda::ReplayTiming t;
    t.warmupReplays = 2;
    t.probeReplays = 1;
    t.batchSeconds = 0.01;
    t.maxBatchReplays = 1000;
    const double seconds = cuda::medianReplaySeconds(exec, m.stream, minSeconds, t) / iterations;
    CUDA_CHECK(cudaGraphExecDestroy(exec));
    return seconds;
}

}  // namespace caustic

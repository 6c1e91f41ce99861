#include "caustic/render/cpu_renderer.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "caustic/base/error.h"
#include "caustic/render/lanes.h"
#include "caustic/scene/physics.h"
#include "caustic/scene/trace.h"

namespace caustic {

namespace {

constexpr int kMaxChunks = 16;
// Chunk buffers may take this much memory together; larger receivers get fewer chunks.
constexpr std::int64_t kChunkBudgetBytes = std::int64_t(1) << 30;
// Samples traced per inner block: the hit arrays of one block stay in L1.
constexpr int kBlock = 256;
constexpr std::int64_t kReduceBlock = 8192;
static_assert(kBlock % kLanes == 0, "a block is whole lanes");

}  // namespace

int CpuRenderer::chunkCountFor(int patches, std::int64_t pixels) {
    const std::int64_t perChunk = std::max<std::int64_t>(1, pixels * std::int64_t(sizeof(double)));
    const std::int64_t byMemory = std::max<std::int64_t>(1, kChunkBudgetBytes / perChunk);
    return static_cast<int>(std::min<std::int64_t>({kMaxChunks, patches, byMemory}));
}

std::int64_t CpuRenderer::bytesFor(int patches, std::int64_t pixels) {
    // The chunk buffers plus the output image and one scratch image, all double.
    return (chunkCountFor(patches, pixels) + 2) * pixels * std::int64_t(sizeof(double));
}

CpuRenderer::CpuRenderer(const Scene& scene, const SurfaceGrid& grid,
                         const RenderSettings& settings, int threads)
    : scene_(scene),
      grid_(grid),
      settings_(settings),
      threads_(threads > 0 ? threads : omp_get_max_threads()) {
    CAUSTIC_CHECK_GE(settings_.samplesPerPatch, 1);
    CAUSTIC_CHECK_EQ(settings_.samplesPerPatch, settings_.sampler.samplesPerPatch);
    params_ = makeTraceParams(scene_, grid_, settings_.samplesPerPatch);
    physics_ = makePhysicsParams(scene_, grid_);
    sampler_ = settings_.sampler;
    const int patches = grid_.patchCount();
    const int n = chunkCountFor(patches, scene_.receiver.pixelCount());
    chunks_.resize(n);
    for (int c = 0; c < n; ++c) {
        chunks_[c].patchBegin = static_cast<int>(std::int64_t(patches) * c / n);
        chunks_[c].patchEnd = static_cast<int>(std::int64_t(patches) * (c + 1) / n);
        if (settings_.accumulation == Accumulation::Float)
            chunks_[c].fluxWf.assign(scene_.receiver.pixelCount(), 0.0f);
        else
            chunks_[c].fluxW.assign(scene_.receiver.pixelCount(), 0.0);
    }
    prepareSamples();
}

void CpuRenderer::prepareSamples() {
    if (sampler_.kind != Sampler::Hammersley) return;
    // The Hammersley set (with its rotation) is the same for every patch: tabulate it once,
    // padded to whole lanes with the patch's centre (traceBlock traces the padding, unused).
    const int n = settings_.samplesPerPatch;
    tableU_.assign(roundUpToLanes(n), 0.5f);
    tableV_.assign(roundUpToLanes(n), 0.5f);
    for (int i = 0; i < n; ++i) {
        const SamplePoint s = samplePoint(sampler_, 0, i);
        tableU_[i] = s.u;
        tableV_[i] = s.v;
    }
}

void CpuRenderer::setSampleSeed(std::uint32_t sampleSeed) {
    sampler_ = reseeded(settings_.sampler, sampleSeed);
    prepareSamples();
}

namespace {

// The trace of one block of samples, apart from the splat and the accumulator, kLanes samples
// per call of the shared physics (lanes.h): vectorised by its number type, not by the
// auto-vectoriser's judgement. u and v hold m samples rounded up to whole lanes (the padding's
// hits are written and ignored); fx, fy, fl as many.
template <LightType L, MaterialType M, typename Span>
CAUSTIC_SIMD_CLONES [[gnu::noinline, gnu::flatten]] void traceBlock(
    const TraceParams& params, const Span& spanPoly, int pi, int pj, const float* __restrict u,
    const float* __restrict v, int m, float* __restrict fx, float* __restrict fy,
    float* __restrict fl) {
    const TraceParams p = params;
    const Span span = spanPoly;
    for (int k = 0; k < m; k += kLanes) {
        const HitT<FloatLanes> h = tracePolySample<L, M, FloatLanes, FloatLanes>(
            p, span, pi, pj, FloatLanes::load(u + k), FloatLanes::load(v + k));
        h.fx.store(fx + k);
        h.fy.store(fy + k);
        h.fluxW.store(fl + k);
    }
}

// The same with the optional physics, in a function of its own for the same reason. Without an
// extended source the samples trace without library calls and the loop vectorises; with one
// (cbrt, sin, cos per sample) it stays scalar. The absorption's exp follows in a loop of its own.
template <LightType L, MaterialType M, bool Source, bool Slab, typename Span>
inline void tracePhysicsLoop(const TraceParams& p, const PhysicsParams& x, const Span& span, int pi,
                             int pj, std::uint32_t key, int s0, const float* __restrict u,
                             const float* __restrict v, int m, float* __restrict fx,
                             float* __restrict fy, float* __restrict fl, float* __restrict path) {
    // Source: called only for an extended source. Without one the wavelength's number is drawn
    // either way (no branch).
    const bool wavelength = !Source || x.wavelengths > 0;
#pragma omp simd
    for (int k = 0; k < m; ++k) {
        float pathMm;
        const Hit h = traceSamplePhysics<L, M, Source, Slab>(
            p, x, span, pi, pj, u[k], v[k], physicsRandom(key, s0 + k, Source, wavelength), pathMm);
        path[k] = pathMm;
        fx[k] = h.fx;
        fy[k] = h.fy;
        fl[k] = h.fluxW;
    }
}

template <LightType L, MaterialType M, bool Slab, typename Span>
inline void tracePhysicsSource(const TraceParams& p, const PhysicsParams& x, const Span& span,
                               int pi, int pj, std::uint32_t key, int s0, const float* __restrict u,
                               const float* __restrict v, int m, float* __restrict fx,
                               float* __restrict fy, float* __restrict fl, float* __restrict path) {
    if (x.lightRadiusMm > 0)
        tracePhysicsLoop<L, M, true, Slab>(p, x, span, pi, pj, key, s0, u, v, m, fx, fy, fl, path);
    else
        tracePhysicsLoop<L, M, false, Slab>(p, x, span, pi, pj, key, s0, u, v, m, fx, fy, fl, path);
}

template <LightType L, MaterialType M, typename Span>
CAUSTIC_SIMD_CLONES [[gnu::noinline, gnu::flatten]] void traceBlockPhysics(
    const TraceParams& params, const PhysicsParams& physics, const Span& spanPoly, int pi, int pj,
    std::uint32_t seed, int patch, int s0, const float* __restrict u, const float* __restrict v,
    int m, float* __restrict fx, float* __restrict fy, float* __restrict fl) {
    const TraceParams p = params;
    const PhysicsParams x = physics;
    const Span span = spanPoly;
    const std::uint32_t key = physicsKey(seed, patch);
    alignas(64) float path[kBlock];
    // A slab only on a refractor (scene_io): no mirror's loop traces a second face.
    constexpr bool refractor = M == MaterialType::Refractive;
    if (refractor && x.slab)
        tracePhysicsSource<L, M, refractor>(p, x, span, pi, pj, key, s0, u, v, m, fx, fy, fl, path);
    else
        tracePhysicsSource<L, M, false>(p, x, span, pi, pj, key, s0, u, v, m, fx, fy, fl, path);
    if (x.absorptionPerMm > 0)
        for (int k = 0; k < m; ++k) fl[k] = absorbed(x, fl[k], path[k]);
}

// Places and deposits a traced block's m hits into buf (a chunk's width x height pixels),
// growing [lo, hi] to cover every pixel written: the footprints over lanes, then the deposit
// one sample after another in sample order (pixels of one block collide), which is
// splatFootprint's. Its own function for the run-time dispatch.
template <SplatKind S, typename A>
CAUSTIC_SIMD_CLONES [[gnu::noinline, gnu::flatten]] void splatBlock(
    const float* __restrict fx, const float* __restrict fy, const float* __restrict fl, int m,
    int width, int height, A* __restrict buf, std::int64_t& loOut, std::int64_t& hiOut) {
    constexpr int kWeights = S == SplatKind::Nearest ? 0 : 4;
    alignas(64) int ix[kBlock], iy[kBlock];
    alignas(64) float flux[kBlock], a[kWeights * kBlock + 1];
    footprintLanes<S, kBlock>(fx, fy, fl, roundUpToLanes(m), width, height, ix, iy, flux, a);
    if constexpr (S == SplatKind::Nearest) {
        std::int64_t lo = loOut, hi = hiOut;
        for (int k = 0; k < m; ++k) {
            if (!(flux[k] > 0.0f)) continue;
            const std::int64_t base = std::int64_t(iy[k]) * width + ix[k];
            buf[base] += flux[k];
            lo = std::min(lo, base);
            hi = std::max(hi, base);
        }
        loOut = lo;
        hiOut = hi;
    } else {
        depositBilinear<kBlock>(ix, iy, flux, a, m, width, height, buf, loOut, hiOut);
    }
}

}  // namespace

template <PatchShape Sh, LightType L, MaterialType M, SplatKind S, typename A, bool X>
void CpuRenderer::renderChunk(Chunk& c, const double* windows) const {
    const int n = settings_.samplesPerPatch;
    const int spansX = grid_.spansX();
    const int width = params_.width, height = params_.height;
    const TraceParams p = params_;
    alignas(64) float fx[kBlock], fy[kBlock], fl[kBlock];
    alignas(64) float us[kBlock], vs[kBlock];
    A* buf;
    if constexpr (std::is_same_v<A, float>)
        buf = c.fluxWf.data();
    else
        buf = c.fluxW.data();
    std::int64_t lo = std::numeric_limits<std::int64_t>::max(), hi = -1;
    for (int patch = c.patchBegin; patch < c.patchEnd; ++patch) {
        const int pi = patch % spansX, pj = patch / spansX;
        // The patch form, once per patch (the CUDA kernel builds the same per block).
        PatchForm<Sh> span;
        patchFormCpu<Sh>(p, windows + windowStart(p, pi, pj), p.zFrameMm, span);
        for (int s0 = 0; s0 < n; s0 += kBlock) {
            const int m = std::min(kBlock, n - s0);
            const float* u = us;
            const float* v = vs;
            if (sampler_.kind == Sampler::Hammersley) {
                u = tableU_.data() + s0;
                v = tableV_.data() + s0;
            } else {
                for (int k = 0; k < m; ++k) {
                    const SamplePoint sp = samplePoint(sampler_, patch, s0 + k);
                    us[k] = sp.u;
                    vs[k] = sp.v;
                }
                for (int k = m; k < roundUpToLanes(m); ++k) us[k] = vs[k] = 0.5f;
            }
            // Trace the block's samples (vectorised), then place and deposit them (scalar).
            if constexpr (X) {
                traceBlockPhysics<L, M>(p, physics_, span, pi, pj, sampler_.seed, patch, s0, u, v,
                                        m, fx, fy, fl);
            } else {
                traceBlock<L, M>(p, span, pi, pj, u, v, m, fx, fy, fl);
            }
            splatBlock<S>(fx, fy, fl, m, width, height, buf, lo, hi);
        }
    }
    c.lo = lo;
    c.hi = hi;
}

template <typename A, bool X>
void CpuRenderer::renderChunkFor(Chunk& c, const double* windows) const {
    withPatchShape(grid_.shape(), [&](auto sh) {
        withSceneFeatures(scene_.light.type, scene_.material.type, settings_.splat,
                          [&](auto l, auto m, auto s) {
                              renderChunk<decltype(sh)::value, decltype(l)::value,
                                          decltype(m)::value, decltype(s)::value, A, X>(c, windows);
                          });
    });
}

const double* CpuRenderer::windowsOf(const double* params, std::vector<double>& scratch) const {
    if (grid_.kind == SurfaceKind::BSpline) return params;
    scratch.resize(grid_.windowCount());
    expandWindows(grid_, params, scratch.data());
    return scratch.data();
}

void CpuRenderer::renderFlux(const double* heights, double* fluxW) {
    const double* h = windowsOf(heights, windows_);
    const int nChunks = static_cast<int>(chunks_.size());

#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_)
    for (int c = 0; c < nChunks; ++c) {
        // Optional physics is a fifth specialisation: off, the paper's loop runs unchanged.
        const bool x = physics_.any();
        if (settings_.accumulation == Accumulation::Float)
            x ? renderChunkFor<float, true>(chunks_[c], h)
              : renderChunkFor<float, false>(chunks_[c], h);
        else
            x ? renderChunkFor<double, true>(chunks_[c], h)
              : renderChunkFor<double, false>(chunks_[c], h);
    }

    // Add the chunk buffers in chunk order, pixel block by pixel block, and clear them again.
    const std::int64_t pixels = scene_.receiver.pixelCount();
    const std::int64_t blocks = (pixels + kReduceBlock - 1) / kReduceBlock;
#pragma omp parallel for schedule(static) num_threads(threads_)
    for (std::int64_t b = 0; b < blocks; ++b) {
        const std::int64_t b0 = b * kReduceBlock, b1 = std::min(pixels, b0 + kReduceBlock);
        std::fill(fluxW + b0, fluxW + b1, 0.0);
        for (Chunk& ch : chunks_) {
            const std::int64_t lo = std::max(b0, ch.lo), hi = std::min(b1 - 1, ch.hi);
            if (ch.fluxWf.empty()) {
                double* src = ch.fluxW.data();
                for (std::int64_t i = lo; i <= hi; ++i) {
                    fluxW[i] += src[i];
                    src[i] = 0.0;
                }
            } else {
                float* src = ch.fluxWf.data();
                for (std::int64_t i = lo; i <= hi; ++i) {
                    fluxW[i] += static_cast<double>(src[i]);
                    src[i] = 0.0f;
                }
            }
        }
    }
}

void CpuRenderer::render(const double* heights, int batch, double* irradiance) {
    const std::int64_t pixels = scene_.receiver.pixelCount();
    const double invArea = 1.0 / scene_.receiver.pixelAreaMm2();
    const std::size_t nc = grid_.parameterCount();
    for (int b = 0; b < batch; ++b) {
        double* out = irradiance + b * pixels;
        renderFlux(heights + b * nc, out);
        for (std::int64_t i = 0; i < pixels; ++i) out[i] *= invArea;
    }
}

Image CpuRenderer::render(const Surface& s) {
    CAUSTIC_CHECK(s.kind() == grid_.kind);
    CAUSTIC_CHECK_EQ(s.nx(), grid_.nx);
    CAUSTIC_CHECK_EQ(s.ny(), grid_.ny);
    Image img(scene_.receiver.width, scene_.receiver.height);
    render(s.heightsMm().data(), 1, img.pixels.data());
    return img;
}

void CpuRenderer::mse(const double* heights, int batch, const double* target, double* mseOut) {
    const std::int64_t pixels = scene_.receiver.pixelCount();
    std::vector<double> img(pixels);
    const std::size_t nc = grid_.parameterCount();
    for (int b = 0; b < batch; ++b) {
        render(heights + b * nc, 1, img.data());
        double acc = 0;
        for (std::int64_t i = 0; i < pixels; ++i) {
            const double d = img[i] - target[i];
            acc += d * d;
        }
        mseOut[b] = acc / static_cast<double>(pixels);
    }
}

double CpuRenderer::incidentFluxW(const double* heights) const {
    const int patches = grid_.patchCount(), spansX = grid_.spansX();
    const int n = settings_.samplesPerPatch;
    std::vector<double> perPatch(patches);  // summed in order below: deterministic
    std::vector<double> scratch;
    const double* windows = windowsOf(heights, scratch);
    withPatchShape(grid_.shape(), [&](auto sh) {
        constexpr PatchShape Sh = decltype(sh)::value;
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (int patch = 0; patch < patches; ++patch) {
            const int pi = patch % spansX, pj = patch / spansX;
            PatchForm<Sh> span;
            patchFormCpu<Sh>(params_, windows + windowStart(params_, pi, pj), params_.zFrameMm,
                             span);
            double acc = 0;
            for (int k = 0; k < n; ++k) {
                const SamplePoint sp = samplePoint(sampler_, patch, k);
                const Incidence in =
                    scene_.light.type == LightType::Point
                        ? illuminatePoly<LightType::Point>(params_, span, pi, pj, sp.u, sp.v)
                        : illuminatePoly<LightType::Directional>(params_, span, pi, pj, sp.u, sp.v);
                acc += in.fluxW;
            }
            perPatch[patch] = acc;
        }
    });
    double total = 0;
    for (double v : perPatch) total += v;
    return total;
}

}  // namespace caustic

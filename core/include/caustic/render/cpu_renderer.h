// The CPU renderer: all cores through OpenMP, bit-identical for any thread count.
//
// Determinism: the patches are cut into a fixed number of chunks that depends only on the
// patch count and the receiver size, never on the thread count. Each chunk accumulates its
// samples in order into its own buffer (float flux per sample, double per pixel); the chunk
// buffers are then added pixel by pixel in chunk order. Each pixel therefore sums the same
// numbers in the same order whatever the threads do.
#pragma once

#include <cstdint>
#include <vector>

#include "caustic/base/image.h"
#include "caustic/render/renderer.h"

namespace caustic {

class CpuRenderer final : public Renderer {
  public:
    // threads: 0 = all cores (OpenMP's default).
    CpuRenderer(const Scene& scene, const SurfaceGrid& grid, const RenderSettings& settings,
                int threads = 0);

    void render(const double* heights, int batch, double* irradiance) override;
    void mse(const double* heights, int batch, const double* target, double* mse) override;
    void setSampleSeed(std::uint32_t sampleSeed) override;
    void jacobianVector(const double* heights, const double* v, double* jv) override;
    void jacobianTransposeVector(const double* heights, const double* w, double* jtw) override;
    std::string name() const override { return "cpu"; }
    const Scene& scene() const override { return scene_; }
    const SurfaceGrid& grid() const override { return grid_; }
    const RenderSettings& settings() const override { return settings_; }

    Image render(const Surface& s);
    // Flux in W each pixel receives (not divided by the pixel area).
    void renderFlux(const double* heights, double* fluxW);
    // Total flux the samples carry onto the surface, before reflection or refraction: the
    // estimate of the flux through the aperture, in W.
    double incidentFluxW(const double* heights) const;

    int chunkCount() const { return static_cast<int>(chunks_.size()); }
    // The chunk count for a patch count and receiver size, and the bytes the renderer holds.
    static int chunkCountFor(int patches, std::int64_t pixels);
    static std::int64_t bytesFor(int patches, std::int64_t pixels);
    int threads() const { return threads_; }

  private:
    struct Chunk {
        int patchBegin = 0, patchEnd = 0;
        std::vector<double> fluxW;     // receiver-sized, kept zero outside [lo, hi] between renders
        std::vector<float> fluxWf;     // the same in float (Accumulation::Float), else empty
        std::int64_t lo = 0, hi = -1;  // pixel index range touched by the last render
    };
    // X: the scene asks for optional physics (physics.h); false runs the paper's model only.
    // Sh: the patches' shape (surface.h). `windows`: the window grid of the surface's
    // parameters (expandWindows; a B-spline's control heights themselves), scene coordinates.
    template <PatchShape Sh, LightType L, MaterialType M, SplatKind S, typename A, bool X>
    void renderChunk(Chunk& c, const double* windows) const;
    template <typename A, bool X>
    void renderChunkFor(Chunk& c, const double* windows) const;
    // The window grid of `params` (the surface's parameters): params itself for a B-spline,
    // else expanded into `scratch`.
    const double* windowsOf(const double* params, std::vector<double>& scratch) const;
    // The derivative passes (cpu_derivatives.cpp): J v into the chunk's buffer, and J^T w of one
    // patch onto its window (16 values, in the window's order). Windows as for renderChunk.
    template <PatchShape Sh, LightType L, MaterialType M, bool X>
    void tangentChunk(Chunk& c, const double* windows, const double* v) const;
    template <PatchShape Sh, LightType L, MaterialType M, bool X>
    void adjointPatch(int patch, const double* windows, const double* w, double* out16) const;
    // The sample points of patch `patch`, samples s0 .. s0+m-1, into u, v (or pointers to the
    // shared Hammersley table).
    void samplePoints(int patch, int s0, int m, float* us, float* vs, const float** u,
                      const float** v) const;
    void prepareSamples();

    Scene scene_;
    SurfaceGrid grid_;
    RenderSettings settings_;
    SamplerParams sampler_;  // the pattern in use: settings_.sampler, possibly reseeded
    TraceParams params_;
    PhysicsParams physics_;
    int threads_;
    std::vector<Chunk> chunks_;
    std::vector<float> tableU_, tableV_;        // Hammersley points, shared by every patch
    std::vector<double> windows_, dirWindows_;  // window grids of meshes and facets
};

}  // namespace caustic

// The renderer interface: forward caustic renders of batches of candidate surfaces, and the
// MSE of each against a target. Implemented on the CPU (cpu_renderer.h) and on CUDA
// (core/cuda). All candidates of one renderer share the scene and the control grid.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "caustic/base/image_ops.h"
#include "caustic/scene/sampling.h"
#include "caustic/scene/scene.h"
#include "caustic/scene/surface.h"
#include "caustic/scene/trace.h"

namespace caustic {

// How the CPU renderer sums splats per pixel: double (default; each pixel's sum keeps ~1e-16
// relative error) or float (half the memory traffic; relative error grows with the samples a
// pixel gets, measured in docs/speed-accuracy.md). The CUDA renderer sums exact integers
// whatever this says.
enum class Accumulation : int { Double = 0, Float = 1 };

struct RenderSettings {
    int samplesPerPatch = 2048;
    SplatKind splat = SplatKind::Nearest;
    Accumulation accumulation = Accumulation::Double;
    SamplerParams sampler;  // its samplesPerPatch is authoritative for jittered grids

    static RenderSettings fromScene(const RenderSpec& spec) {
        RenderSettings s;
        s.sampler = makeSamplerParams(spec.sampler, spec.samplesPerPatch, spec.seed);
        s.samplesPerPatch = s.sampler.samplesPerPatch;
        s.splat = spec.splat;
        return s;
    }
};

// The 2n height vectors whose images difference columns i0 .. i0+n-1 of a central-difference
// Jacobian at theta (p values): theta + h e_i, then theta - h e_i, for each i in turn.
void centralDifferenceProbes(const double* theta, int p, int i0, int n, double hMm,
                             std::vector<double>& heights);

class Renderer {
  public:
    virtual ~Renderer() = default;

    // heights: batch * nx*ny control heights in mm (x fastest, one surface after another).
    // irradiance: batch * width*height values in W/mm^2 (Image layout).
    virtual void render(const double* heights, int batch, double* irradiance) = 0;

    // mse[b] = mean over pixels of (irradiance_b - target)^2, target in W/mm^2.
    virtual void mse(const double* heights, int batch, const double* target, double* mse) = 0;

    // Re-randomises the sample pattern for the following calls (sampling.h's reseeded: a
    // Cranley-Patterson rotation of the Hammersley set, a derived seed for random and
    // jittered); 0 restores the scene's own pattern. Optimizers use it to average the
    // sampling error out instead of fitting it (common random numbers within a batch).
    virtual void setSampleSeed(std::uint32_t sampleSeed) = 0;

    // J^T J / N of the images' central-difference Jacobian at heights theta (p = nx*ny values):
    // column i of J is (image(theta + h e_i) - image(theta - h e_i)) / (2h), N the pixel count.
    // jtj: p x p, symmetric. 2p renders. This version renders in batches and multiplies in host
    // memory; the CUDA renderer keeps J on the device and sends back only J^T J.
    virtual void jacobianGram(const double* theta, double hMm, double* jtj);

    // Exact derivatives of the image with respect to the control heights (sample_derivative.h).
    // They exist for the bilinear splat only (differentiable()); the nearest splat's image is
    // piecewise constant in the hit positions. Both take the heights of one surface (nx*ny, mm).
    //   jacobianVector:          jv = J v, pixel values in W/mm^2 per mm of v (v: nx*ny values)
    //   jacobianTransposeVector: jtw = J^T w, jtw_i = sum_k w_k dI_k/dh_i (w: pixel values)
    // with I the irradiance image of render(). Each costs about one render with dual numbers.
    virtual void jacobianVector(const double* heights, const double* v, double* jv) = 0;
    virtual void jacobianTransposeVector(const double* heights, const double* w, double* jtw) = 0;
    bool differentiable() const { return settings().splat == SplatKind::Bilinear; }

    // The fit |F (I - T)|^2 (optimize/image_fit.h), F = D B a comparison filter (image_ops.h,
    // GaussianFilter; its image the receiver's), in three products:
    //   filteredResidual:                r = F I(h) - t, t = F T given (filter.outputCount())
    //   filteredJacobianTransposeVector: out = J^T F^T w (nx*ny values; w: outputCount())
    //   jacobianNormalProduct:           out = J^T F^T F J v, Gauss-Newton's matrix times v
    // These versions call render, jacobianVector, filter.apply, filter.applyTranspose and
    // jacobianTransposeVector in turn; a renderer whose passes run on a device does the same
    // there (filtersOnDevice), with the same bits, and moves only heights, v or w and the
    // results, not images.
    virtual void filteredResidual(const double* heights, const GaussianFilter& filter,
                                  const double* filteredTarget, double* r);
    virtual void filteredJacobianTransposeVector(const double* heights, const double* w,
                                                 const GaussianFilter& filter, double* out);
    virtual void jacobianNormalProduct(const double* heights, const double* v,
                                       const GaussianFilter& filter, double* out);
    virtual bool filtersOnDevice() const { return false; }

    virtual std::string name() const = 0;
    virtual const Scene& scene() const = 0;
    virtual const SurfaceGrid& grid() const = 0;
    virtual const RenderSettings& settings() const = 0;

    std::int64_t samplesPerEvaluation() const {
        return std::int64_t(grid().patchCount()) * settings().samplesPerPatch;
    }
};

}  // namespace caustic

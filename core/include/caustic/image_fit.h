// The design objective as a least-squares fit of images, with exact derivatives.
//
//   f(h) = |r(h)|^2 / N,   r(h) = B (I(h) - T)
//
// I(h): the irradiance the renderer casts from control heights h (W/mm^2, Renderer::render),
// T: the target at the receiver resolution (W/mm^2), B: a Gaussian comparison blur
// (GaussianFilter, symmetric; sigma 0: none), N: the pixel count. With sigma 0, f is the MSE
// of Objective (objective.h). The derivatives need a differentiable renderer (bilinear splat,
// Renderer::differentiable):
//   gradient            2/N J^T B r        one render and one adjoint pass
//   residual Jacobian   B J v, J^T B w     one tangent or adjoint pass each (Gauss-Newton)
// Renders and derivative passes are counted, each candidate of a batch as one render.
//
// With a tape (evaluation_tape.h) every call is recorded, or replayed without rendering: its
// f, gradient and J^T B w as recorded. The pixel-sized outputs (the residual, B J v) are not
// recorded: the gradient methods use them only as the w of a following J^T B w, whose output
// is; replayed, they are NaN.
#pragma once

#include <cstdint>
#include <vector>

#include "caustic/evaluation_tape.h"
#include "caustic/image.h"
#include "caustic/image_ops.h"
#include "caustic/renderer.h"

namespace caustic {

class ImageFit {
  public:
    // target: W/mm^2 at the receiver resolution.
    ImageFit(Renderer& renderer, const Image& target, double blurSigmaPx = 0);

    int dimension() const { return renderer_.grid().parameterCount(); }
    std::int64_t residualCount() const { return pixels_; }
    double blurSigmaPx() const { return blur_.sigmaPx(); }
    Renderer& renderer() { return renderer_; }

    // f at one surface; residual (pixels values, may be null) gets r.
    double value(const double* heights, double* residual = nullptr);
    // f of `batch` surfaces (batch * dimension() heights), one batch of renders.
    void values(const double* heights, int batch, double* f);
    // f and its gradient (dimension() values, per mm); residual as for value.
    double valueAndGradient(const double* heights, double* gradient, double* residual = nullptr);
    // out = B J v (pixels values) and out = J^T B w (dimension() values) at heights.
    void residualJacobianVector(const double* heights, const double* v, double* out);
    void residualJacobianTransposeVector(const double* heights, const double* w, double* out);

    void setTape(EvaluationTape* tape) { tape_ = tape; }

    std::int64_t renders() const { return renders_; }
    std::int64_t derivativePasses() const { return derivativePasses_; }

  private:
    double render(const double* heights, double* residual);  // value without the tape
    void renderValues(const double* heights, int batch, double* f);

    Renderer& renderer_;
    std::int64_t pixels_;
    GaussianFilter blur_;
    std::vector<double> target_;         // T
    std::vector<double> blurredTarget_;  // B T
    std::vector<double> image_, scratch_;
    std::int64_t renders_ = 0, derivativePasses_ = 0;
    EvaluationTape* tape_ = nullptr;
};

}  // namespace caustic

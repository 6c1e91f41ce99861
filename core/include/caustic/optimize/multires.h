// A multi-resolution parametrization of the control heights, for the optimizers.
//
//   theta = theta0 + S u_fine + sum_l w_l * B_l(u_l)
//
// u_fine has one value per control point, S is a diagonal scale (default 1: see
// diagonalScales below); u_l is an m_l x m_l grid spanning the control
// grid, spread onto it by B_l (bilinear interpolation) and weighted by w_l. The optimizer
// works on u = (u_fine, u_1, ...). Coarse levels move whole regions at once: the large-scale
// height modes, which change the caustic little and so get tiny steps from a gradient
// method in plain heights, get steps w_l^2 times larger (the update acts as the
// preconditioner P P^T on the height gradient). With no levels it is the identity: the
// paper's SPSA on the heights.
#pragma once

#include <memory>
#include <vector>

#include "caustic/optimize/objective.h"
#include "caustic/scene/surface.h"

namespace caustic {

struct MultiresLevel {
    int grid = 4;         // m: coarse values per axis (>= 2)
    double weight = 1.0;  // w
};

// theta = theta0 + P u for a linear map P: the coordinates an optimizer works in.
class Parametrization {
  public:
    virtual ~Parametrization() = default;
    virtual int fineCount() const = 0;  // control heights
    virtual int dimension() const = 0;  // optimizer coordinates
    // theta = theta0 + P u (theta0 and theta: fineCount values, u: dimension values).
    virtual void apply(const double* theta0, const double* u, double* theta) const = 0;
    virtual bool identity() const = 0;

    std::vector<double> apply(const std::vector<double>& theta0,
                              const std::vector<double>& u) const;
    // Median over control points of |(P d)_i| for Rademacher d, averaged over `samples`
    // draws: the factor by which a unit step in u moves a typical height (the median, so that
    // a few strongly scaled heights do not shrink everybody else's steps).
    double typicalGain(int samples = 16) const;
};

class MultiresParametrization final : public Parametrization {
  public:
    MultiresParametrization(int nx, int ny, std::vector<MultiresLevel> levels,
                            std::vector<double> fineScale = {});

    int fineCount() const override { return nx_ * ny_; }
    int dimension() const override { return dimension_; }
    bool identity() const override { return levels_.empty() && fineScale_.empty(); }
    const std::vector<double>& fineScale() const { return fineScale_; }
    const std::vector<MultiresLevel>& levels() const { return levels_; }
    using Parametrization::apply;
    void apply(const double* theta0, const double* u, double* theta) const override;

  private:
    int nx_, ny_;
    std::vector<MultiresLevel> levels_;
    std::vector<double> fineScale_;  // empty: all 1
    int dimension_;
};

// Keeps the surface's mean height over the aperture: theta = theta0 + v - (w . v) 1 with
// v = inner(u) (or u itself without an inner parametrization) and w the exact weights of the
// control heights in the aperture mean (meanHeightWeights). For a water surface this is its
// volume, which waves do not change; it removes the least observable direction of a
// refractor's reconstruction (a height offset that a deformation nearly compensates).
class MeanPreservingParametrization final : public Parametrization {
  public:
    // g: a B-spline or a mesh (a facet grid has no mean height that a deformation compensates).
    MeanPreservingParametrization(const SurfaceGrid& g, std::unique_ptr<Parametrization> inner);
    int fineCount() const override { return static_cast<int>(w_.size()); }
    int dimension() const override { return inner_ ? inner_->dimension() : fineCount(); }
    bool identity() const override { return false; }
    using Parametrization::apply;
    void apply(const double* theta0, const double* u, double* theta) const override;

  private:
    std::vector<double> w_;
    std::unique_ptr<Parametrization> inner_;
    mutable std::vector<double> scratch_;
};

// Weights of the control heights in the surface's mean height over the aperture (sum 1):
// w_ij = a_i b_j with a_i = (1 / (nx-3)) * sum over the spans s touching i of the integral of
// basis function i - s over the span (1/24, 11/24, 11/24, 1/24).
std::vector<double> meanHeightWeights(int nx, int ny);
// The same for any surface: a B-spline's as above, a mesh's from its triangles (each quad's
// mean is (h00 + 2 h10 + 2 h01 + h11) / 6); empty for facets, whose heights are independent
// pieces (nothing to keep).
std::vector<double> meanHeightWeights(const SurfaceGrid& g);

// Jacobi scaling from the objective's curvature along each height: s_i = sqrt(median(d) / d_i)
// with d_i = y(th + h e_i) + y(th - h e_i) - 2 y(th) (central second differences, 2 * p
// evaluations in one batch), clamped to [1/maxScale, maxScale]. Heights that move the caustic
// little (the outer ring of control points, the corners above all) then take proportionally
// larger steps. h is the probe in mm.
std::vector<double> diagonalScales(BatchFunction& f, const std::vector<double>& theta, double hMm,
                                   double maxScale);

// f(theta0 + P u) as a function of u.
class ReparametrizedFunction final : public BatchFunction {
  public:
    ReparametrizedFunction(BatchFunction& f, const Parametrization& p, std::vector<double> theta0)
        : f_(f), p_(p), theta0_(std::move(theta0)) {}
    int dimension() const override { return p_.dimension(); }
    void setSampleSeed(std::uint32_t seed) override { f_.setSampleSeed(seed); }

  protected:
    void evaluateBatch(const double* u, int batch, double* out) override;

  private:
    BatchFunction& f_;
    const Parametrization& p_;
    std::vector<double> theta0_;
    std::vector<double> scratch_;
};

}  // namespace caustic

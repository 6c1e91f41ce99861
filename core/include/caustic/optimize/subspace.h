// Coarse B-spline coordinates for a fine control grid, the engine's coarse-to-fine stages.
//
//   h = h0 + Q u
//
// u: the mx x my control heights of a coarser uniform cubic B-spline over the same aperture
// (mm, x fastest); Q: the fine grid's quasi-interpolant of that spline (Surface::
// fitFunction's rule at the fine Greville abscissae, the coarse polynomials continued outside
// the aperture as evaluate() does). The surface h0 + Q u is then the fine spline closest to
// "h0 plus a coarse deformation": an optimizer in u moves whole regions at once and cannot fold
// the caustic finer than the coarse pitch. Q is separable (Q = Qy (x) Qx, 1-D matrices of
// fine x coarse entries, each row and column a band of a few entries), so applying it or its
// transpose costs a few operations per fine control height, whatever the coarse grid.
#pragma once

#include <vector>

namespace caustic {

class CoarseSubspace {
  public:
    // fine: nx x ny control points (>= 4 each); coarse: mx x my (4 <= m).
    CoarseSubspace(int nx, int ny, int mx, int my);

    int fineCount() const { return nx_ * ny_; }
    int coarseCount() const { return mx_ * my_; }
    int coarseNx() const { return mx_; }
    int coarseNy() const { return my_; }

    // dh = Q u (fineCount values from coarseCount values).
    void apply(const double* u, double* dh) const;
    // gu = Q^T g (coarseCount values from fineCount values): the gradient in u of a function
    // of h whose gradient in h is g.
    void applyTranspose(const double* g, double* gu) const;

    // The 1-D operator of n fine from m coarse control points, n x m row-major.
    static std::vector<double> quasiInterpolant1d(int n, int m);

  private:
    // Where a 1-D operator's rows and columns are not zero: row i's entries lie in columns
    // rowLo[i]..rowHi[i], column a's in rows colLo[a]..colHi[a] (empty: hi < lo).
    struct Band {
        std::vector<int> rowLo, rowHi, colLo, colHi;
    };
    static Band bandOf(const std::vector<double>& q, int n, int m);

    int nx_, ny_, mx_, my_;
    std::vector<double> qx_, qy_;  // nx x mx, ny x my, row-major
    Band bx_, by_;
    mutable std::vector<double> scratch_;
};

}  // namespace caustic

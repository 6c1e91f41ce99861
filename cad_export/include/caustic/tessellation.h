// Where to sample a B-spline height field so that the piecewise-linear surface through the
// samples stays within a chord tolerance of the exact one.
//
// The grid is a tensor grid whose lines include every span border; each span column (row)
// is cut into equal steps. Cells are split into two triangles. For linear interpolation on
// a triangle, |z - L| <= M R^2 / 2, where R is the radius of the triangle's smallest
// enclosing circle and M bounds the spectral norm of the Hessian of z on it (Waldron,
// "The error in linear interpolation at the vertices of a simplex", SIAM J. Numer. Anal.
// 35, 1998). A right triangle with legs dx, dy has R^2 = (dx^2 + dy^2) / 4. M is bounded
// per span from the control heights: z_xx is a B-spline of degree (1, 3) whose coefficients
// are the second differences of the heights divided by hx^2 (a convex combination of
// them, so its largest magnitude bounds |z_xx|), z_xy one of degree (2, 2) with the mixed
// differences divided by hx*hy, and ||H|| <= max(|z_xx| + |z_xy|, |z_xy| + |z_yy|).
// Steps with dx^2 <= 4 tol / M and dy^2 <= 4 tol / M then give |z - L| <= tol on every
// triangle: a bound, not an estimate.
#pragma once

#include <vector>

#include "caustic/scene/surface.h"

namespace caustic {

struct TessellationGrid {
    std::vector<int> stepsX, stepsY;  // steps per span column (row)
    long long columns = 0, rows = 0;  // cells along x and y (sums of the steps)
    double boundMm = 0;               // proven bound on |z - L| over all triangles
    // Grid lines, increasing, from x0 to x1 (y0 to y1); left empty by chooseTessellation
    // when the grid would have more than maxCells cells.
    std::vector<double> xsMm, ysMm;
    long long cells() const { return columns * rows; }
};

// Everything here is of B-spline surfaces (checked); a mesh or a facet grid is its own exact
// tessellation (faceted_part.h).

// Per-span bound on the spectral norm of the Hessian of z (1/mm); nx-3 by ny-3 values,
// x fastest.
std::vector<double> hessianBounds(const Surface& surface);

// The coarsest grid of the form above whose bound is <= tolMm, with at least minSteps
// steps per span and axis; stepsScale >= 1 multiplies the steps (refinement beyond the
// bound). Grid lines are filled only when cells() <= maxCells.
TessellationGrid chooseTessellation(const Surface& surface, double tolMm, int minSteps = 1,
                                    double stepsScale = 1.0, long long maxCells = 1ll << 40);

// The grid with explicit steps per span column and row.
TessellationGrid makeTessellation(const Surface& surface, std::vector<int> stepsX,
                                  std::vector<int> stepsY);

}  // namespace caustic

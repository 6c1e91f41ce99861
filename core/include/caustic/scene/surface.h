// Height fields z(x, y) over a rectangular aperture: the B-spline of the paper (bspline.h), a
// triangle mesh over a vertex grid (mesh_patch.h) and disconnected planar facets, behind one
// layout (SurfaceGrid) that the renderers, the derivatives, the optimizers, the tolerance study
// and the exporters all take.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "caustic/base/config.h"
#include "caustic/base/vec.h"
#include "caustic/scene/bspline.h"
#include "caustic/scene/mesh_patch.h"

namespace caustic {

// What a surface is made of (docs/scene-format.md, "surface"):
//   BSpline  the paper's C2 cubic B-spline height field (bspline.h): nx x ny control heights;
//   Mesh     a connected triangle mesh over a regular grid of nx x ny vertices, each quad cut
//            along its (1, 0)-(0, 1) diagonal (mesh_patch.h), flat or smoothly shaded;
//   Facets   nx x ny disconnected planar facets tiling the aperture, each with its own height
//            and tilt (the micro-facets of the paper's Fig. 5).
enum class SurfaceKind : int { BSpline = 0, Mesh = 1, Facets = 2 };
enum class Shading : int { Flat = 0, Smooth = 1 };
// How the renderers evaluate a patch: a bicubic in power form (SpanPoly: B-spline spans and the
// facets, which are planes) or two triangles (TrianglePair: the mesh).
enum class PatchShape : int { Bicubic = 0, Triangles = 1 };

// The fixed x,y layout of a height field and of its parameters. Plain data: it goes to the
// device as it is.
//
// Patches: the rectangles the renderers sample, spansX() x spansY() of them, patch (i, j)
// covering x in [x0 + i hx, x0 + (i+1) hx], y likewise; they tile the aperture exactly. A
// B-spline has nx - 3 spans per axis, a mesh nx - 1 quads, a facet grid nx facets.
//
// Parameters (what the optimizers move, all in mm): a B-spline's nx*ny control heights and a
// mesh's nx*ny vertex heights (x fastest); for facets three blocks of nx*ny values: the heights
// of the facets' centres, then their rises along x (the height gained across the facet's
// width, mm), then along y. Facet (i, j) is z = h + rx (u - 1/2) + ry (v - 1/2), u, v in [0, 1].
//
// Windows: every patch reads its geometry from a 4 x 4 window of a "window grid" of heights,
// windowNx() x windowNy(), starting at windowStart(i, j): for a B-spline the control grid
// itself (the span's 16 control heights); for a mesh the vertex grid with a ring of ghost
// vertices, linear extrapolations of the border (expandWindows); for facets one window of its
// own per facet (step 4), the 16 control heights of the B-spline span equal to the facet's plane.
// The renderers then share one sample loop, and one scatter of derivatives, for all three.
struct SurfaceGrid {
    SurfaceKind kind = SurfaceKind::BSpline;
    Shading shading = Shading::Flat;  // mesh only
    int nx = 4, ny = 4;               // control points, vertices or facets per axis
    double x0Mm = 0, y0Mm = 0;        // aperture corner (minimum x, minimum y)
    double hxMm = 1, hyMm = 1;        // patch pitch
    // The height of the local frame the renderers' float arithmetic runs in (trace.h): heights,
    // light and receiver are taken relative to it, in double, before they become floats.
    // frameHeightMm below: 0 unless the surface sits more than half an aperture away from z = 0.
    double zFrameMm = 0;

    CAUSTIC_CPU_GPU int spansX() const { return spansOf(nx); }
    CAUSTIC_CPU_GPU int spansY() const { return spansOf(ny); }
    CAUSTIC_CPU_GPU int patchCount() const { return spansX() * spansY(); }
    CAUSTIC_CPU_GPU double x1Mm() const { return x0Mm + hxMm * spansX(); }
    CAUSTIC_CPU_GPU double y1Mm() const { return y0Mm + hyMm * spansY(); }
    CAUSTIC_CPU_GPU int parameterCount() const {
        return (kind == SurfaceKind::Facets ? 3 : 1) * nx * ny;
    }
    CAUSTIC_CPU_GPU PatchShape shape() const {
        return kind == SurfaceKind::Mesh ? PatchShape::Triangles : PatchShape::Bicubic;
    }
    CAUSTIC_CPU_GPU bool smooth() const { return shading == Shading::Smooth; }
    // Where parameter point (i, j) sits in x, y: a control point's Greville abscissa, a vertex,
    // a facet's centre.
    CAUSTIC_CPU_GPU double controlXMm(int i) const { return x0Mm + (i + offset()) * hxMm; }
    CAUSTIC_CPU_GPU double controlYMm(int j) const { return y0Mm + (j + offset()) * hyMm; }

    CAUSTIC_CPU_GPU int windowStep() const { return kind == SurfaceKind::Facets ? 4 : 1; }
    CAUSTIC_CPU_GPU int windowNx() const { return windowsOf(nx); }
    CAUSTIC_CPU_GPU int windowNy() const { return windowsOf(ny); }
    CAUSTIC_CPU_GPU int windowCount() const { return windowNx() * windowNy(); }
    CAUSTIC_CPU_GPU int windowStart(int pi, int pj) const {
        return windowStep() * (pj * windowNx() + pi);
    }

  private:
    CAUSTIC_CPU_GPU int spansOf(int n) const {
        return kind == SurfaceKind::BSpline ? n - 3 : kind == SurfaceKind::Mesh ? n - 1 : n;
    }
    CAUSTIC_CPU_GPU int windowsOf(int n) const {
        return kind == SurfaceKind::BSpline ? n : kind == SurfaceKind::Mesh ? n + 2 : 4 * n;
    }
    CAUSTIC_CPU_GPU double offset() const {
        return kind == SurfaceKind::BSpline ? -1.0 : kind == SurfaceKind::Mesh ? 0.0 : 0.5;
    }
};

// The smallest nx (and ny) of a kind: 4 control points, 2 vertices, 1 facet.
int minimumGridPoints(SurfaceKind kind);
// "bspline", "mesh", "facets"; "flat", "smooth".
const char* surfaceKindName(SurfaceKind kind);
const char* shadingName(Shading shading);
// "B-spline 12 x 12 control points", "flat-shaded mesh 9 x 9 vertices", "32 x 32 facets".
std::string gridDescription(const SurfaceGrid& g);
// The scene and surface files' key of the grid size: "control_points", "vertices", "facets".
const char* gridKeyName(SurfaceKind kind);

// The window grid (windowCount() heights) of a surface's parameters (parameterCount() values):
// linear, window = E params. A B-spline's is a copy.
void expandWindows(const SurfaceGrid& g, const double* params, double* window);
// Its transpose, params = E^T window: what a gradient over the window heights is over the
// parameters (J^T w of the renderers).
void foldWindows(const SurfaceGrid& g, const double* window, double* params);

// The frame coordinate for values around `centreMm` on a part `extentMm` across: a multiple of
// the power of two Q >= extentMm nearest to centreMm (0 while |centreMm| < Q/2). Coarse on
// purpose: ordinary scenes keep the frame at the origin, and the frame does not move with
// small changes of the heights.
double frameCoordinateMm(double centreMm, double extentMm);

struct Aperture {
    double x0Mm = 0, x1Mm = 0, y0Mm = 0, y1Mm = 0;
    double widthMm() const { return x1Mm - x0Mm; }
    double heightMm() const { return y1Mm - y0Mm; }
    double areaMm2() const { return widthMm() * heightMm(); }
};

// Height, gradient and Hessian of z(x, y) in mm, mm/mm and 1/mm.
struct HeightDerivatives {
    double z, zx, zy, zxx, zxy, zyy;
};

// A height field with its parameters (SurfaceGrid: B-spline control heights, mesh vertex
// heights or facet heights and rises, parameterCount() values in mm).
class Surface {
  public:
    Surface() = default;
    // A B-spline (nx, ny >= 4).
    Surface(Aperture aperture, int nx, int ny, std::vector<double> heightsMm);
    // Any kind; empty parameters: all 0.
    Surface(SurfaceKind kind, Shading shading, Aperture aperture, int nx, int ny,
            std::vector<double> paramsMm);

    const Aperture& aperture() const { return aperture_; }
    const SurfaceGrid& grid() const { return grid_; }
    int nx() const { return grid_.nx; }
    int ny() const { return grid_.ny; }
    SurfaceKind kind() const { return grid_.kind; }
    // The same kind, grid and aperture with other parameters.
    Surface withParameters(std::vector<double> paramsMm) const {
        return Surface(grid_.kind, grid_.shading, aperture_, grid_.nx, grid_.ny,
                       std::move(paramsMm));
    }
    // The parameter count (heightsMm().size()).
    int controlCount() const { return grid_.parameterCount(); }
    const std::vector<double>& heightsMm() const { return heightsMm_; }
    std::vector<double>& heightsMm() { return heightsMm_; }
    double heightMm(int i, int j) const { return heightsMm_[j * grid_.nx + i]; }

    // grid().zFrameMm follows the heights given to the constructor or set by fitFunction; heights
    // changed through heightsMm() keep the frame (any frame is correct; a near one is precise).

    // z and its first and second derivatives at (x, y); points outside the aperture are
    // evaluated on the nearest border patch (its polynomial or plane continued), not clamped.
    // A mesh's and a facet's second derivatives are 0 (planar pieces); a mesh point on a
    // triangle's edge belongs to the lower one, a point between facets to the facet on its +x
    // (+y) side, except at the aperture's far edges.
    HeightDerivatives evaluate(double xMm, double yMm) const;
    double heightAt(double xMm, double yMm) const { return evaluate(xMm, yMm).z; }
    // heightAt on the tensor grid xs x ys, row-major (ys outer): the same values up to rounding,
    // at 4 (|xs| ny + |xs| |ys|) multiplications instead of 32 |xs| |ys| (GridRows below).
    std::vector<double> heightsOnGrid(const std::vector<double>& xsMm,
                                      const std::vector<double>& ysMm) const;

    // Sets every parameter so that the surface approximates z(x,y) = f. B-spline: reproduces f
    // exactly when f is a polynomial of degree <= 1 per axis, and a close quasi-interpolant
    // otherwise: the cubic B-spline quasi-interpolant c_i = (-f_{i-1} + 8 f_i - f_{i+1}) / 6 at
    // the Greville points, which reproduces cubics exactly in 1-D. Mesh: f at the vertices.
    // Facets: f at each centre, the rises f's differences across the facet's midlines (exact
    // for planes; for a quadratic the facet's slope is that of its centre).
    template <typename F>
    void fitFunction(F&& f);

  private:
    void updateFrame();  // grid_.zFrameMm from the mean height
    HeightDerivatives evaluatePiecewise(double xMm, double yMm) const;  // mesh, facets

    Aperture aperture_{};
    SurfaceGrid grid_{};
    std::vector<double> heightsMm_;
};

// Heights along rows y = const at fixed xs: every control row combined along x once (ny |xs|
// values), then each row y from four of them. Row by row, so that a fine grid needs no
// |xs| |ys| buffer.
class GridRows {
  public:
    GridRows(const Surface& s, std::vector<double> xsMm);
    // z(xs[c], yMm) into out[c], c < xs.size().
    void row(double yMm, double* out) const;

  private:
    const SurfaceGrid grid_;
    std::size_t mx_;
    std::vector<double> combined_;  // ny x |xs|
};

template <typename F>
void Surface::fitFunction(F&& f) {
    const int nx = grid_.nx, ny = grid_.ny;
    if (grid_.kind != SurfaceKind::BSpline) {
        const std::size_t n = std::size_t(nx) * ny;
        for (int j = 0; j < ny; ++j) {
            for (int i = 0; i < nx; ++i) {
                const double x = grid_.controlXMm(i), y = grid_.controlYMm(j);
                const std::size_t k = std::size_t(j) * nx + i;
                heightsMm_[k] = f(x, y);
                if (grid_.kind == SurfaceKind::Facets) {
                    const double ax = 0.5 * grid_.hxMm, ay = 0.5 * grid_.hyMm;
                    heightsMm_[n + k] = f(x + ax, y) - f(x - ax, y);
                    heightsMm_[2 * n + k] = f(x, y + ay) - f(x, y - ay);
                }
            }
        }
        updateFrame();
        return;
    }
    const double hx = grid_.hxMm, hy = grid_.hyMm;
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            const double x = grid_.controlXMm(i), y = grid_.controlYMm(j);
            double acc = 0;
            const double w[3] = {-1.0 / 6.0, 8.0 / 6.0, -1.0 / 6.0};
            for (int b = -1; b <= 1; ++b)
                for (int a = -1; a <= 1; ++a)
                    acc += w[a + 1] * w[b + 1] * f(x + a * hx, y + b * hy);
            heightsMm_[j * nx + i] = acc;
        }
    }
    updateFrame();
}

}  // namespace caustic

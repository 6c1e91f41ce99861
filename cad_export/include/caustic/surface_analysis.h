// The manufacturability math of a height field z(x, y): slopes, principal curvatures and
// integrals, from Surface::evaluate (gradient and Hessian) for a B-spline, and exactly from
// the planar pieces for a mesh or a facet grid (creases and steps instead of curvature). No
// CAD library needed.
//
// Curvatures are those of the graph with the upward normal n = (-z_x, -z_y, 1) / w,
// w = sqrt(1 + z_x^2 + z_y^2): the eigenvalues of the shape operator I^-1 II, with
// I = [[1 + z_x^2, z_x z_y], [z_x z_y, 1 + z_y^2]] and II = [[z_xx, z_xy], [z_xy, z_yy]] / w.
// A positive curvature bends the surface towards +z: its centre of curvature lies above,
// so seen from above the surface is concave there (a valley), with radius 1/k.
#pragma once

#include <cstdint>
#include <optional>

#include "caustic/scene/surface.h"
#include "caustic/tessellation.h"

namespace caustic {

struct PrincipalCurvatures {
    double kMin, kMax;  // 1/mm, kMin <= kMax; mean H = (kMin + kMax) / 2, Gauss K = kMin kMax
};

PrincipalCurvatures principalCurvatures(const HeightDerivatives& d);

// Angle between the surface normal and the z axis, in degrees.
double slopeDeg(const HeightDerivatives& d);

// A value and where on the aperture it occurs.
struct SurfaceExtreme {
    double value = 0;
    double xMm = 0, yMm = 0;
};

// A mesh's creases: the angle between the normals of two triangles sharing an edge (0 where
// they are coplanar), at the edge's midpoint. A crease is a valley seen from above when each
// triangle rises above the other's plane (the surface bends towards +z there).
struct CreaseAnalysis {
    long long edges = 0;                       // edges between two triangles
    SurfaceExtreme maxDeg;                     // the sharpest crease, degrees
    SurfaceExtreme maxValleyUpDeg;             // the sharpest valley seen from above (0: none)
    SurfaceExtreme maxValleyDownDeg;           // the sharpest valley seen from below (0: none)
    long long valleysUp = 0, valleysDown = 0;  // creases sharper than 1e-9 rad of each kind
};

// A facet grid's steps: the height difference of two neighbouring facets along their shared
// edge (linear along it, so largest at an end).
struct StepAnalysis {
    long long sharedEdges = 0;
    SurfaceExtreme maxStepMm;  // at the edge's end where it is largest
};

struct SurfaceAnalysis {
    // The kind of the surface analysed.
    SurfaceKind kind = SurfaceKind::BSpline;
    SurfaceExtreme zMin, zMax;        // mm
    SurfaceExtreme maxSlopeDeg;       // degrees from horizontal
    SurfaceExtreme maxCurvatureUp;    // largest kMax > 0 (1/mm), 0 where none: valleys from above
    SurfaceExtreme maxCurvatureDown;  // largest -kMin > 0 (1/mm), 0 where none: valleys from below
    double heightIntegralMm3 = 0;     // exact integral of z over the aperture
    double areaMm2 = 0;               // area of the curved face
    std::int64_t samples = 0;         // points where z, slope and curvature were evaluated
    double sampleBoundMm = 0;         // z between samples differs from them by at most this
    std::optional<CreaseAnalysis> creases;  // a mesh's
    std::optional<StepAnalysis> steps;      // a facet grid's
};

// B-spline: samples z, slope and curvature on the tessellation grid for tolMm with at least
// 8 steps per span (so the height range is exact to tolMm), and integrates z exactly
// (Gauss-Legendre, 2 points per span and axis: z is bicubic on each span). The area uses 6
// points. Mesh and facets: analysePiecewise (tolMm unused).
SurfaceAnalysis analyseSurface(const Surface& surface, double tolMm);

// A mesh or a facet grid, exactly: heights at the vertices or facet corners, the slope of
// every triangle or facet, the height integral and area summed over them (curvatures 0:
// every piece is planar), and the creases (mesh) or steps (facets). sampleBoundMm = 0.
SurfaceAnalysis analysePiecewise(const Surface& surface);

// Exact integral of z over the aperture (mm^3), for every kind.
double heightIntegralMm3(const Surface& surface);

// Volume swept by the face moved along its normal by 0..t towards `side` (-1: below, +1:
// above): the integral over the face of t + (t^2/2) 2H' + (t^3/3) K, where H' is the mean
// curvature seen from the free side (Steiner's formula); 8-point Gauss-Legendre per span.
// B-spline surfaces only (checked).
double shellVolumeMm3(const Surface& surface, double thicknessMm, int side);

}  // namespace caustic

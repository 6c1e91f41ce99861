// Closed forms for the flux through a flat aperture, the references of the flux tests and of
// `caustic info`.
#pragma once

#include "caustic/scene/scene.h"
#include "caustic/scene/surface.h"

namespace caustic {

// Solid angle (sr) of the rectangle [x0,x1] x [y0,y1] in a plane, seen from a point at
// in-plane position (px, py) and distance d > 0 from the plane.
double rectangleSolidAngleSr(double x0, double x1, double y0, double y1, double px, double py,
                             double d);

// Flux (W) the scene's light sends through its aperture when the surface is the plane
// z = zMm: I * solid angle for a point light, E * |D.z| * area for a directional one.
double flatApertureFluxW(const Scene& scene, double zMm);

// The most flux the scene's light could send through the surface, in W: the reference of the
// CUDA renderer's fixed-point unit (flux_quantum.h). A directional light: E * aperture area.
// A point light: I times the solid angle of the ball around the aperture that reaches
// kReferenceHeightWidths aperture widths above and below the grid's frame height (4 pi when
// the light is inside it). Light from a point 1e6 aperture widths away is then counted in
// units of its own size, not of 4 pi I; a surface that leaves the ball raises the renderer's
// out-of-range status (never a silent loss). Times the reflectance for a mirror.
inline constexpr double kReferenceHeightWidths = 8.0;
double referenceFluxW(const Scene& scene, const SurfaceGrid& grid);

}  // namespace caustic

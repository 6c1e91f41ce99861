// Closed forms for the flux through a flat aperture, the references of the flux tests and of
// `caustic info`.
#pragma once

#include "caustic/bspline.h"
#include "caustic/scene.h"

namespace caustic {

// Solid angle (sr) of the rectangle [x0,x1] x [y0,y1] in a plane, seen from a point at
// in-plane position (px, py) and distance d > 0 from the plane.
double rectangleSolidAngleSr(double x0, double x1, double y0, double y1, double px, double py,
                             double d);

// Flux (W) the scene's light sends through its aperture when the surface is the plane
// z = zMm: I * solid angle for a point light, E * |D.z| * area for a directional one.
double flatApertureFluxW(const Scene& scene, double zMm);

}  // namespace caustic

// Specular optics at one interface: mirror reflection and Snell refraction. T is float or
// double, or a dual number (dual.h) that carries derivatives along.
#pragma once

#include <cmath>

#include "caustic/base/config.h"
#include "caustic/base/dual.h"
#include "caustic/base/vec.h"

namespace caustic {

// The interactions take directions of any length, as the tracer carries them (normalising
// costs a square root and a division per vector; the receiver intersection needs only the
// direction of the outgoing ray). With d the incoming direction and n the surface normal:
//   dn = n . d,  invNormDir = 1 / (|n| |d|),  dirPerNormal = |d| / |n|,
// so that cos(incidence) = |dn| * invNormDir. Both return a vector along the outgoing ray
// whose length is |d|.

// Mirror reflection: d - 2 (d^ . n^) n^ |d| = d - (2 dn / |n|^2) n.
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> reflectScaled(Vec3<T> d, Vec3<T> n, T dn, T invNormDir,
                                             T dirPerNormal) {
    const T g = T(-2) * dn * (invNormDir * dirPerNormal);  // 1/|n|^2 = invNormDir * dirPerNormal
    return {mulAdd(g, n.x, d.x), mulAdd(g, n.y, d.y), mulAdd(g, n.z, d.z)};
}

// Snell refraction from index n1 into n2, eta = n1 / n2, either orientation of n. `ok` turns
// false on total internal reflection (the caller drops the sample: single bounce); the
// returned vector is then meaningless but finite. Branch-free, so that the sample loop
// vectorises: n is oriented against d with a sign. `ok` is a bool, or a mask per lane for
// lanes of samples (MaskOf, dual.h).
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> refractScaled(Vec3<T> d, Vec3<T> n, T dn, T invNormDir,
                                             T dirPerNormal, T eta, MaskOf<T>& ok) {
    const T side = gselect(dn < T(0), T(1), T(-1));
    const T cosi = gabs(dn) * invNormDir;  // |n^.d^|
    const T k = mulAdd(-eta * eta, mulAdd(-cosi, cosi, T(1)), T(1));
    ok = k >= T(0);
    const T sk = gsqrt(gselect(k > T(0), k, T(0)));
    // eta d^ + (eta cosi - sk) side n^, times |d|.
    const T g = (mulAdd(eta, cosi, -sk) * side) * dirPerNormal;
    return {mulAdd(g, n.x, eta * d.x), mulAdd(g, n.y, eta * d.y), mulAdd(g, n.z, eta * d.z)};
}

// Snell refraction through a horizontal face (normal +-z), eta = n1 / n2, d of any length: the
// components along the face scale by eta and z follows from the length, so that the result
// has length |d| and goes on to d's side of the face; `ok` as for refractScaled. The ray of
// refractScaled with n = (0, 0, 1), without its cancellation between eta d.z and the normal's
// share: leaving glass of index 2 at 25 degrees inside, that z is good to some 20 ulp, this
// one to a few (|d|^2 - eta^2 (d.x^2 + d.y^2) cancels only as far as the angles do).
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> refractHorizontal(Vec3<T> d, T eta, MaskOf<T>& ok) {
    const T along = mulAdd(d.x, d.x, d.y * d.y);
    const T k = mulAdd(d.z, d.z, (T(1) - eta * eta) * along);  // (out.z)^2
    ok = k >= T(0);
    const T z = gsqrt(gselect(k > T(0), k, T(0)));
    return {eta * d.x, eta * d.y, gselect(d.z < T(0), -z, z)};
}

// The same for unit d and n.
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> reflect(Vec3<T> d, Vec3<T> n) {
    return reflectScaled(d, n, dotFused(n, d), T(1), T(1));
}
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> refract(Vec3<T> d, Vec3<T> n, T eta, MaskOf<T>& ok) {
    return refractScaled(d, n, dotFused(n, d), T(1), T(1), eta, ok);
}

// Critical angle (radians, from the normal) for light going from n1 into n2 < n1.
inline double criticalAngleRad(double n1, double n2) {
    return std::asin(n2 / n1);
}

}  // namespace caustic

// Specular optics at one interface: mirror reflection and Snell refraction.
#pragma once

#include <cmath>

#include "caustic/config.h"
#include "caustic/vec.h"

namespace caustic {

// Mirror reflection of the unit direction d about the unit normal n (either orientation).
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> reflect(Vec3<T> d, Vec3<T> n) {
    return d - (T(2) * dot(d, n)) * n;
}

// Snell refraction of the unit direction d at a surface with unit normal n (either
// orientation), going from index n1 into index n2, eta = n1 / n2. `ok` turns false on total
// internal reflection (the caller drops the sample: single bounce); the returned direction
// is then meaningless but finite.
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> refract(Vec3<T> d, Vec3<T> n, T eta, bool& ok) {
    // Branch-free so that the sample loop vectorises: orient n against d with a sign.
    const T dn = dot(n, d);
    const T side = dn < T(0) ? T(1) : T(-1);
    const T cosi = -dn * side;  // |n.d|
    const T k = T(1) - eta * eta * (T(1) - cosi * cosi);
    ok = k >= T(0);
    const T sk = std::sqrt(k > T(0) ? k : T(0));
    return eta * d + ((eta * cosi - sk) * side) * n;
}

// Critical angle (radians, from the normal) for light going from n1 into n2 < n1.
inline double criticalAngleRad(double n1, double n2) {
    return std::asin(n2 / n1);
}

}  // namespace caustic

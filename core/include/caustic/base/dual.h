// Forward-mode derivatives: a number with its partial derivatives along N directions.
//
// Dual<T, N> carries a value v and d[k] = dv/dx_k. Every operation computes its value with the
// same IEEE operation on v as the plain arithmetic would (a * b is v_a * v_b, mulAdd is one
// fused multiply-add), so a function written once for a scalar type T returns bit for bit the
// same value when it runs on Dual<T, N>, plus the derivatives (trace.h's sample functions).
// Plain data with constructors: it crosses the device boundary as it is.
//
// The generic functions below (gsqrt, gabs, gexp) take float, double and Dual alike, so that
// the sample code names one function whatever its number type.
#pragma once

#include <cmath>

#include "caustic/base/config.h"
#include "caustic/base/vec.h"

namespace caustic {

template <typename T, int N>
struct Dual {
    T v;
    T d[N];

    Dual() = default;
    // A constant: every derivative zero.
    CAUSTIC_CPU_GPU Dual(T value) : v(value) {  // NOLINT: constants convert implicitly
        for (int k = 0; k < N; ++k) d[k] = T(0);
    }
    // The independent variable number k (dv/dx_k = 1).
    CAUSTIC_CPU_GPU static Dual variable(T value, int k) {
        Dual r(value);
        r.d[k] = T(1);
        return r;
    }
};

using Dual3f = Dual<float, 3>;

template <typename T>
struct IsDual {
    static constexpr bool value = false;
};
template <typename T, int N>
struct IsDual<Dual<T, N>> {
    static constexpr bool value = true;
};

// What a comparison of two T gives: bool for plain and dual numbers (whose comparisons look at
// the value); lanes.h's FloatLanes, one mask per lane.
template <typename T>
struct MaskOfT {
    using type = bool;
};
template <typename T>
using MaskOf = typename MaskOfT<T>::type;
template <typename T, int N>
struct MaskOfT<Dual<T, N>> {
    using type = MaskOf<T>;
};

// The plain number a lane type is made of (lanes.h's FloatLanes: float); T itself otherwise.
// A constant of the physics converted to it stays one number, which the lanes' operations
// broadcast, rather than a vector of lanes built inside the sample loop.
template <typename T>
struct ScalarOfT {
    using type = T;
};
template <typename T>
using ScalarOf = typename ScalarOfT<T>::type;

// The value of a plain number or of a dual number.
template <typename T>
CAUSTIC_CPU_GPU inline T valueOf(T x) {
    return x;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline T valueOf(const Dual<T, N>& x) {
    return x.v;
}

template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator+(const Dual<T, N>& a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = a.v + b.v;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] + b.d[k];
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator-(const Dual<T, N>& a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = a.v - b.v;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] - b.d[k];
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator-(const Dual<T, N>& a) {
    Dual<T, N> r;
    r.v = -a.v;
    for (int k = 0; k < N; ++k) r.d[k] = -a.d[k];
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator*(const Dual<T, N>& a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = a.v * b.v;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] * b.v + a.v * b.d[k];
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator/(const Dual<T, N>& a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = a.v / b.v;
    const T inv = T(1) / b.v;
    for (int k = 0; k < N; ++k) r.d[k] = (a.d[k] - r.v * b.d[k]) * inv;
    return r;
}

// With a plain number on one side (no derivative arithmetic for the constant).
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator+(const Dual<T, N>& a, T b) {
    Dual<T, N> r = a;
    r.v = a.v + b;
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator+(T a, const Dual<T, N>& b) {
    Dual<T, N> r = b;
    r.v = a + b.v;
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator-(const Dual<T, N>& a, T b) {
    Dual<T, N> r = a;
    r.v = a.v - b;
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator-(T a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = a - b.v;
    for (int k = 0; k < N; ++k) r.d[k] = -b.d[k];
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator*(const Dual<T, N>& a, T b) {
    Dual<T, N> r;
    r.v = a.v * b;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] * b;
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator*(T a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = a * b.v;
    for (int k = 0; k < N; ++k) r.d[k] = a * b.d[k];
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator/(const Dual<T, N>& a, T b) {
    Dual<T, N> r;
    r.v = a.v / b;
    const T inv = T(1) / b;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] * inv;
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> operator/(T a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = a / b.v;
    const T s = -r.v / b.v;  // d(a / b) = -a / b^2 db
    for (int k = 0; k < N; ++k) r.d[k] = s * b.d[k];
    return r;
}

// Comparisons look at the values only (a bool, or a mask for lanes: MaskOf).
template <typename T, int N>
CAUSTIC_CPU_GPU inline MaskOf<T> operator<(const Dual<T, N>& a, T b) {
    return a.v < b;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline MaskOf<T> operator>(const Dual<T, N>& a, T b) {
    return a.v > b;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline MaskOf<T> operator<=(const Dual<T, N>& a, T b) {
    return a.v <= b;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline MaskOf<T> operator>=(const Dual<T, N>& a, T b) {
    return a.v >= b;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline MaskOf<T> operator<(const Dual<T, N>& a, const Dual<T, N>& b) {
    return a.v < b.v;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline MaskOf<T> operator>(const Dual<T, N>& a, const Dual<T, N>& b) {
    return a.v > b.v;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline MaskOf<T> operator>=(const Dual<T, N>& a, const Dual<T, N>& b) {
    return a.v >= b.v;
}

// a * b + c with the value rounded once, as mulAdd (vec.h) on plain numbers.
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> mulAdd(const Dual<T, N>& a, const Dual<T, N>& b,
                                         const Dual<T, N>& c) {
    Dual<T, N> r;
    r.v = mulAdd(a.v, b.v, c.v);
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] * b.v + a.v * b.d[k] + c.d[k];
    return r;
}

// c ? a : b, for plain and dual numbers alike; on dual numbers component by component, so
// that a loop around it has selects rather than branches and vectorises.
template <typename T>
CAUSTIC_CPU_GPU inline T gselect(bool c, T a, T b) {
    return c ? a : b;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> gselect(bool c, const Dual<T, N>& a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = c ? a.v : b.v;
    for (int k = 0; k < N; ++k) r.d[k] = c ? a.d[k] : b.d[k];
    return r;
}

// Generic square root, absolute value and exponential.
CAUSTIC_CPU_GPU inline float gsqrt(float x) {
    return std::sqrt(x);
}
CAUSTIC_CPU_GPU inline double gsqrt(double x) {
    return std::sqrt(x);
}
CAUSTIC_CPU_GPU inline float gabs(float x) {
    return std::fabs(x);
}
CAUSTIC_CPU_GPU inline double gabs(double x) {
    return std::fabs(x);
}
CAUSTIC_CPU_GPU inline float gexp(float x) {
    return std::exp(x);
}
CAUSTIC_CPU_GPU inline double gexp(double x) {
    return std::exp(x);
}
// d sqrt(x) = dx / (2 sqrt(x)), taken as 0 at x = 0: where a ray meets the critical angle the
// derivative is infinite, and a clamped argument (refractScaled's k beyond it) has none.
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> gsqrt(const Dual<T, N>& x) {
    Dual<T, N> r;
    r.v = gsqrt(x.v);
    const T s = gselect(r.v > T(0), T(0.5) / r.v, T(0));
    for (int k = 0; k < N; ++k) r.d[k] = s * x.d[k];
    return r;
}
// d|x| = sign(x) dx (0 at x = 0).
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> gabs(const Dual<T, N>& x) {
    Dual<T, N> r;
    r.v = gabs(x.v);
    const T s = gselect(x.v > T(0), T(1), gselect(x.v < T(0), T(-1), T(0)));
    for (int k = 0; k < N; ++k) r.d[k] = s * x.d[k];
    return r;
}
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> gexp(const Dual<T, N>& x) {
    Dual<T, N> r;
    r.v = gexp(x.v);
    for (int k = 0; k < N; ++k) r.d[k] = r.v * x.d[k];
    return r;
}

// A vector of dual numbers against a plain vector (a direction), without derivative
// arithmetic for the constant.
template <typename T, int N>
CAUSTIC_CPU_GPU inline Dual<T, N> dotFused(const Vec3<Dual<T, N>>& a, Vec3<T> b) {
    // mulAdd(a.x, b.x, mulAdd(a.y, b.y, a.z * b.z)) with constant b.
    Dual<T, N> r;
    r.v = mulAdd(a.x.v, b.x, mulAdd(a.y.v, b.y, a.z.v * b.z));
    for (int k = 0; k < N; ++k) r.d[k] = a.x.d[k] * b.x + a.y.d[k] * b.y + a.z.d[k] * b.z;
    return r;
}

// A plain vector as a vector of T (constants for dual T).
template <typename T, typename S>
CAUSTIC_CPU_GPU inline Vec3<T> liftVec(Vec3<S> a) {
    return {T(a.x), T(a.y), T(a.z)};
}

}  // namespace caustic

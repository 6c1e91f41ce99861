// A small 3-vector usable on CPU and GPU. Plain data: no constructors beyond aggregates,
// so it crosses the device boundary as it is.
#pragma once

#include <cmath>

#include "caustic/base/config.h"

namespace caustic {

// a * b + c rounded once (IEEE fused multiply-add): the same bits on CPU and GPU, unlike a
// contraction the compiler may or may not make (the build forbids those: -ffp-contract=off,
// --fmad=false). On x86 it needs FMA hardware to be fast (-march=native); elsewhere libm
// computes the same value in software.
CAUSTIC_CPU_GPU inline float mulAdd(float a, float b, float c) {
#if CAUSTIC_IS_GPU_CODE
    return __fmaf_rn(a, b, c);
#else
    return std::fma(a, b, c);
#endif
}
CAUSTIC_CPU_GPU inline double mulAdd(double a, double b, double c) {
#if CAUSTIC_IS_GPU_CODE
    return __fma_rn(a, b, c);
#else
    return std::fma(a, b, c);
#endif
}

template <typename T>
struct Vec3 {
    T x, y, z;
};

using Vec3f = Vec3<float>;
using Vec3d = Vec3<double>;

template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> operator+(Vec3<T> a, Vec3<T> b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> operator-(Vec3<T> a, Vec3<T> b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
// A vector of T less a vector of another number type U (a dual or double point less a float
// light position): the result keeps T.
template <typename T, typename U>
CAUSTIC_CPU_GPU inline Vec3<T> operator-(Vec3<T> a, Vec3<U> b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> operator-(Vec3<T> a) {
    return {-a.x, -a.y, -a.z};
}
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> operator*(T s, Vec3<T> a) {
    return {s * a.x, s * a.y, s * a.z};
}
template <typename T>
CAUSTIC_CPU_GPU inline T dot(Vec3<T> a, Vec3<T> b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
// The dot product with fused multiply-adds: x*x' + (y*y' + z*z'), two roundings fewer.
template <typename T>
CAUSTIC_CPU_GPU inline T dotFused(Vec3<T> a, Vec3<T> b) {
    return mulAdd(a.x, b.x, mulAdd(a.y, b.y, a.z * b.z));
}
// The same against a vector of another number type (a float direction).
template <typename T, typename U>
CAUSTIC_CPU_GPU inline T dotFused(Vec3<T> a, Vec3<U> b) {
    return mulAdd(a.x, T(b.x), mulAdd(a.y, T(b.y), a.z * T(b.z)));
}
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> cross(Vec3<T> a, Vec3<T> b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <typename T>
CAUSTIC_CPU_GPU inline T length(Vec3<T> a) {
    return std::sqrt(dot(a, a));
}
template <typename T>
CAUSTIC_CPU_GPU inline Vec3<T> normalize(Vec3<T> a) {
    return (T(1) / length(a)) * a;
}
template <typename To, typename From>
CAUSTIC_CPU_GPU inline Vec3<To> vec_cast(Vec3<From> a) {
    return {static_cast<To>(a.x), static_cast<To>(a.y), static_cast<To>(a.z)};
}

}  // namespace caustic

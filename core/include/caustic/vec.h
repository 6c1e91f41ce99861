// A small 3-vector usable on CPU and GPU. Plain data: no constructors beyond aggregates,
// so it crosses the device boundary as it is.
#pragma once

#include <cmath>

#include "caustic/config.h"

namespace caustic {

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

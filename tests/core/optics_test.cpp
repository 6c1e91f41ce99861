#include "caustic/scene/optics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace caustic {
namespace {

Vec3d randomUnit(std::mt19937& rng) {
    std::normal_distribution<double> n;
    return normalize(Vec3d{n(rng), n(rng), n(rng)});
}

TEST(Optics, RefractionObeysSnellsLaw) {
    std::mt19937 rng(1);
    for (int k = 0; k < 1000; ++k) {
        const Vec3d d = randomUnit(rng), n = randomUnit(rng);
        const double n1 = 1.0, n2 = 1.0 + 0.8 * (k % 5) / 4.0;
        bool ok;
        const Vec3d t = refract(d, n, n1 / n2, ok);
        ASSERT_TRUE(ok);  // into a denser medium: never total reflection
        const double sinI = length(cross(d, n)), sinT = length(cross(t, n));
        EXPECT_NEAR(n1 * sinI, n2 * sinT, 1e-12);
        EXPECT_NEAR(length(t), 1.0, 1e-12);
        // coplanar with d and n, and on the far side of the surface
        EXPECT_NEAR(dot(t, cross(d, n)), 0.0, 1e-12);
        EXPECT_GT(dot(t, n) * dot(d, n), 0.0);
    }
}

TEST(Optics, TotalInternalReflectionBeyondTheCriticalAngle) {
    const double n1 = 1.5, n2 = 1.0;
    const double crit = criticalAngleRad(n1, n2);
    const Vec3d n{0, 0, 1};
    for (double a : {crit - 1e-3, crit + 1e-3}) {
        const Vec3d d{std::sin(a), 0, -std::cos(a)};
        bool ok;
        const Vec3d t = refract(d, n, n1 / n2, ok);
        EXPECT_EQ(ok, a < crit) << "angle " << a;
        EXPECT_TRUE(std::isfinite(t.x) && std::isfinite(t.z));
    }
}

TEST(Optics, ReflectionKeepsTheAngleAndTheLength) {
    std::mt19937 rng(2);
    for (int k = 0; k < 1000; ++k) {
        const Vec3d d = randomUnit(rng), n = randomUnit(rng);
        const Vec3d r = reflect(d, n);
        EXPECT_NEAR(length(r), 1.0, 1e-12);
        EXPECT_NEAR(dot(r, n), -dot(d, n), 1e-12);
        EXPECT_NEAR(dot(r + d, cross(n, cross(d, n))), 2 * dot(d, cross(n, cross(d, n))), 1e-12);
    }
}

TEST(Optics, ScaledInteractionsMatchTheUnitOnesTimesTheIncomingLength) {
    // The tracer passes unnormalised vectors with the scalars of their normalisation; the
    // result must be the unit-vector result times |d|, whatever the lengths of d and n.
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> scale(0.01, 100.0);
    for (int k = 0; k < 1000; ++k) {
        const Vec3d d = randomUnit(rng), n = randomUnit(rng);
        const double a = scale(rng), b = scale(rng);
        const Vec3d D = a * d, N = b * n;
        const double dn = dot(N, D), invNormDir = 1.0 / (a * b), dirPerNormal = a / b;
        const Vec3d r = reflectScaled(D, N, dn, invNormDir, dirPerNormal);
        const Vec3d r1 = a * reflect(d, n);
        EXPECT_NEAR(length(r - r1), 0.0, 1e-12 * a);
        const double eta = 0.6 + 0.1 * (k % 10);  // into denser and rarer media: some TIR
        bool ok, ok1;
        const Vec3d t = refractScaled(D, N, dn, invNormDir, dirPerNormal, eta, ok);
        const Vec3d t1 = a * refract(d, n, eta, ok1);
        EXPECT_EQ(ok, ok1);
        if (ok) {
            EXPECT_NEAR(length(t - t1), 0.0, 1e-12 * a);
        }
    }
}

TEST(Optics, HorizontalRefractionIsSnellsThroughAFlatFace) {
    // The same ray as refract with the normal +z, of d's length, on d's side of the face, and
    // total internal reflection at the same angles.
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> scale(0.01, 100.0);
    const Vec3d up{0, 0, 1};
    int reflected = 0;
    for (int k = 0; k < 1000; ++k) {
        const Vec3d d = randomUnit(rng);
        const double a = scale(rng), eta = 0.6 + 0.1 * (k % 10);
        bool ok, ok1;
        const Vec3d t = refractHorizontal(a * d, eta, ok);
        const Vec3d t1 = a * refract(d, up, eta, ok1);
        EXPECT_EQ(ok, ok1);
        reflected += !ok;
        if (ok) {
            EXPECT_NEAR(length(t - t1), 0.0, 1e-12 * a);
            EXPECT_GT(t.z * d.z, 0.0);
        }
    }
    EXPECT_GT(reflected, 50);
}

}  // namespace
}  // namespace caustic

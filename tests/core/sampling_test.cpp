#include "caustic/scene/sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

namespace caustic {
namespace {

double integrate(const SamplerParams& p, int patch) {
    // A smooth integrand with known integral over [0,1]^2.
    double acc = 0;
    for (int i = 0; i < p.samplesPerPatch; ++i) {
        const SamplePoint s = samplePoint(p, patch, i);
        acc += std::exp(s.u) * std::cos(1.3 * s.v);
    }
    return acc / p.samplesPerPatch;
}

const double kExact = (std::exp(1.0) - 1.0) * std::sin(1.3) / 1.3;

TEST(Sampling, HammersleyMatchesEq3) {
    const SamplerParams p = makeSamplerParams(Sampler::Hammersley, 8, 0);
    const float expectV[8] = {0, 0.5f, 0.25f, 0.75f, 0.125f, 0.625f, 0.375f, 0.875f};
    for (int i = 0; i < 8; ++i) {
        const SamplePoint s = samplePoint(p, 3, i);
        EXPECT_FLOAT_EQ(s.u, (static_cast<float>(i) + 0.5f) / 8);
        EXPECT_FLOAT_EQ(s.v, expectV[i]);
    }
}

TEST(Sampling, PointsLieInTheUnitSquare) {
    for (Sampler k : {Sampler::Hammersley, Sampler::Random, Sampler::Jittered}) {
        const SamplerParams p = makeSamplerParams(k, 1000, 9);
        for (int i = 0; i < p.samplesPerPatch; ++i) {
            const SamplePoint s = samplePoint(p, 17, i);
            EXPECT_GE(s.u, 0.0f);
            EXPECT_LT(s.u, 1.0f);
            EXPECT_GE(s.v, 0.0f);
            EXPECT_LT(s.v, 1.0f);
        }
    }
}

TEST(Sampling, HammersleyErrorFallsFasterThanRandom) {
    // Least-squares slope of log(error) against log(n) for n = 64 ... 16384. Random: RMS error
    // over 64 independent point sets (Monte Carlo, n^-1/2). Hammersley: its one point set
    // (quasi-Monte Carlo, about log(n)/n).
    std::vector<double> logN, logH, logR;
    for (int n = 64; n <= 16384; n *= 4) {
        const double h =
            std::fabs(integrate(makeSamplerParams(Sampler::Hammersley, n, 0), 0) - kExact);
        double r2 = 0;
        for (int set = 0; set < 64; ++set) {
            const double e =
                integrate(makeSamplerParams(Sampler::Random, n, 100u + set), set) - kExact;
            r2 += e * e;
        }
        logN.push_back(std::log(double(n)));
        logH.push_back(std::log(h));
        logR.push_back(0.5 * std::log(r2 / 64));
    }
    auto slope = [&](const std::vector<double>& y) {
        const double m = double(y.size());
        double sx = 0, sy = 0, sxx = 0, sxy = 0;
        for (std::size_t i = 0; i < y.size(); ++i) {
            sx += logN[i];
            sy += y[i];
            sxx += logN[i] * logN[i];
            sxy += logN[i] * y[i];
        }
        return (m * sxy - sx * sy) / (m * sxx - sx * sx);
    };
    const double slopeH = slope(logH), slopeR = slope(logR);
    EXPECT_LT(slopeH, -0.65);
    EXPECT_NEAR(slopeR, -0.5, 0.12);
    EXPECT_LT(slopeH, slopeR - 0.15);
    EXPECT_LT(std::exp(logH.back()), std::exp(logR.back()) / 10);
}

TEST(Sampling, JitteredStratifies) {
    const SamplerParams p = makeSamplerParams(Sampler::Jittered, 100, 1);
    ASSERT_EQ(p.samplesPerPatch, 100);
    std::set<int> cells;
    for (int i = 0; i < 100; ++i) {
        const SamplePoint s = samplePoint(p, 0, i);
        cells.insert(int(s.u * 10) + 10 * int(s.v * 10));
    }
    EXPECT_EQ(cells.size(), 100u);  // one point per cell
}

TEST(Sampling, SameSeedSameSamplesOtherSeedOthers) {
    const SamplerParams a = makeSamplerParams(Sampler::Random, 64, 5);
    const SamplerParams b = makeSamplerParams(Sampler::Random, 64, 6);
    const SamplerParams a2 = makeSamplerParams(Sampler::Random, 64, 5);
    int otherSeed = 0, otherPatch = 0;
    for (int i = 0; i < 64; ++i) {
        EXPECT_EQ(samplePoint(a, 2, i).u, samplePoint(a2, 2, i).u);
        EXPECT_EQ(samplePoint(a, 2, i).v, samplePoint(a2, 2, i).v);
        otherSeed += samplePoint(a, 2, i).u != samplePoint(b, 2, i).u;
        otherPatch += samplePoint(a, 2, i).u != samplePoint(a, 3, i).u;
    }
    EXPECT_GT(otherSeed, 60);
    EXPECT_GT(otherPatch, 60);
}

}  // namespace
}  // namespace caustic

// Random vectors and dot products for tests of linear maps (adjoints, derivatives).
#pragma once

#include <cstddef>
#include <random>
#include <vector>

namespace caustic::test {

// n values uniform in [-amp, amp), the same for the same seed.
inline std::vector<double> randomVector(std::size_t n, unsigned seed, double amp = 1.0) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-amp, amp);
    std::vector<double> v(n);
    for (double& x : v) x = u(rng);
    return v;
}

// sum a[i] b[i] over a's length (b at least as long).
inline double dotProduct(const std::vector<double>& a, const std::vector<double>& b) {
    double s = 0;
    for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
    return s;
}

}  // namespace caustic::test

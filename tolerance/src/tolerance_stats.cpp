#include "caustic/tolerance_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "caustic/base/error.h"

namespace caustic {

double quantileSorted(const std::vector<double>& s, double q) {
    if (s.empty()) return std::numeric_limits<double>::quiet_NaN();
    const double h = (double(s.size()) - 1.0) * q;
    const std::size_t lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(s.size() - 1, lo + 1);
    const double f = h - double(lo);
    // Exact at order statistics (f = 0), also for infinite values.
    return f == 0 ? s[lo] : s[lo] + f * (s[hi] - s[lo]);
}

MetricSummary summarise(const std::vector<double>& values, Better better, double nominal) {
    MetricSummary m;
    std::vector<double> v;
    v.reserve(values.size());
    for (double x : values)
        if (!std::isnan(x)) v.push_back(x);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    m.count = static_cast<int>(v.size());
    if (v.empty()) {
        m.mean = m.std = m.min = m.max = m.p50 = m.p90 = m.p95 = m.p99 = m.worst = nan;
        return m;
    }
    double sum = 0;
    for (double x : v) sum += x;
    m.mean = sum / double(v.size());
    double ss = 0;
    for (double x : v) ss += (x - m.mean) * (x - m.mean);
    m.std = v.size() > 1 ? std::sqrt(ss / double(v.size() - 1)) : 0.0;
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    m.min = s.front();
    m.max = s.back();
    auto level = [&](double p) {
        return better == Better::Higher ? quantileSorted(s, 1.0 - p) : quantileSorted(s, p);
    };
    m.p50 = level(0.50);
    m.p90 = level(0.90);
    m.p95 = level(0.95);
    m.p99 = level(0.99);
    // The worst trial, first in input order among equals.
    int worst = -1;
    double wv = 0;
    for (std::size_t i = 0; i < values.size(); ++i) {
        const double x = values[i];
        if (std::isnan(x)) continue;
        const double badness = better == Better::Lower    ? x
                               : better == Better::Higher ? -x
                                                          : std::fabs(x - nominal);
        if (worst < 0 || badness > wv) {
            worst = static_cast<int>(i);
            wv = badness;
        }
    }
    m.worstIndex = worst;
    m.worst = values[worst];
    return m;
}

Interval wilsonInterval(int k, int n, double z) {
    CAUSTIC_CHECK_GE(k, 0);
    CAUSTIC_CHECK_LE(k, n);
    if (n == 0) return {0.0, 1.0};
    const double nn = n, p = k / nn, z2 = z * z;
    const double d = 1.0 + z2 / nn;
    const double centre = (p + z2 / (2 * nn)) / d;
    const double half = z / d * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn));
    return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

}  // namespace caustic

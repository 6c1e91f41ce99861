// Statistics of Monte Carlo trials: quantiles, per-metric summaries, yield intervals.
#pragma once

#include <string>
#include <vector>

#include "caustic/image_metrics.h"

namespace caustic {

// The q-quantile (q in [0, 1]) of ascending `sorted` values by linear interpolation between
// order statistics (Hyndman and Fan's type 7, numpy's default). NaN when empty.
double quantileSorted(const std::vector<double>& sorted, double q);

// Summary of one metric over the trials. NaN values are left out (count says how many were
// used). pXX is the level that XX% of the trials meet or beat: the XX-th percentile for a
// lower-is-better metric, the (100-XX)-th for a higher-is-better one, the plain XX-th
// percentile otherwise. worst is the largest value (lower is better), the smallest (higher is
// better), or the one farthest from `nominal` (neither); worstIndex its position in the input.
struct MetricSummary {
    int count = 0;
    double mean = 0, std = 0, min = 0, max = 0;
    double p50 = 0, p90 = 0, p95 = 0, p99 = 0;
    double worst = 0;
    int worstIndex = -1;
};
MetricSummary summarise(const std::vector<double>& values, Better better, double nominal);

// The Wilson score interval for a binomial proportion k/n (Wilson 1927): with z the normal
// quantile of the confidence level (1.959963984540054 for 95%),
//   centre = (p + z^2/(2n)) / (1 + z^2/n),  half = z/(1 + z^2/n) sqrt(p(1-p)/n + z^2/(4n^2)).
// It stays inside [0, 1] and is sensible at k = 0 and k = n, where the normal interval is not.
struct Interval {
    double lo = 0, hi = 0;
};
inline constexpr double kZ95 = 1.959963984540054;
Interval wilsonInterval(int successes, int trials, double z = kZ95);

}  // namespace caustic

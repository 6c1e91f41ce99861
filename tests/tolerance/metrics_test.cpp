// Image metrics and statistics: closed forms and published values.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "caustic/base/error.h"
#include "caustic/image_metrics.h"
#include "caustic/ssim.h"
#include "caustic/tolerance_spec.h"
#include "caustic/tolerance_stats.h"

namespace caustic {
namespace {

Image pattern(int w, int h) {
    Image img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            img.at(x, y) =
                0.5 + 0.4 * std::sin(0.3 * x) * std::cos(0.2 * y) + (x > w / 2 ? 0.1 : 0);
    return img;
}

Receiver receiver(int w, int h) {
    Receiver r;
    r.zMm = 100;
    r.x0Mm = -w;  // 2 mm pixels
    r.x1Mm = w;
    r.y0Mm = -h;
    r.y1Mm = h;
    r.width = w;
    r.height = h;
    return r;
}

// To rounding: with fused multiply-adds mu_x^2 + mu_y^2 and 2 mu_x mu_y may round apart.
TEST(Ssim, OfAnImageWithItselfIsOne) {
    const Image a = pattern(40, 30);
    EXPECT_NEAR(ssim(a, a, 1.0), 1.0, 1e-14);
    const Image small = pattern(7, 5);  // smaller than the window: cut windows
    EXPECT_NEAR(ssim(small, small, 1.0), 1.0, 1e-14);
    Image b = a;
    b.at(20, 15) += 0.1;  // one pixel off: visibly below 1
    EXPECT_LT(ssim(b, a, 1.0), 1.0 - 1e-5);
}

// Constant images: no structure, so SSIM = (2 a b + C1) / (a^2 + b^2 + C1).
TEST(Ssim, OfConstantImagesIsTheLuminanceTerm) {
    const double a = 0.3, b = 0.5, L = 2.0, c1 = (0.01 * L) * (0.01 * L);
    EXPECT_NEAR(ssim(Image(32, 32, a), Image(32, 32, b), L),
                (2 * a * b + c1) / (a * a + b * b + c1), 1e-12);
}

TEST(Ssim, DropsAsNoiseGrows) {
    const Image ref = pattern(64, 64);
    std::mt19937 rng(1);
    std::normal_distribution<double> n(0, 1);
    Image noise(64, 64);
    for (double& v : noise.pixels) v = n(rng);
    double last = 1.0;
    for (double sigma : {0.01, 0.03, 0.1, 0.3}) {
        Image a = ref;
        for (std::size_t i = 0; i < a.pixels.size(); ++i) a.pixels[i] += sigma * noise.pixels[i];
        const double s = ssim(a, ref, 1.0);
        EXPECT_LT(s, last) << sigma;
        last = s;
    }
    EXPECT_LT(last, 0.5);
}

TEST(ImageMetrics, AnOffsetGivesItsMseRelRmsAndPsnr) {
    const int w = 32, h = 24;
    const Receiver r = receiver(w, h);
    const Image nominal = pattern(w, h);
    Image target = nominal;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            if (x < 4) target.at(x, y) = 0;  // outside the support
    const MetricEvaluator ev(r, nominal, target, 1e6, 0.01, 0.0);
    Image a = nominal;
    const double d = 0.02;
    for (double& v : a.pixels) v += d;
    MetricValues m{};
    ev.evaluate(a.pixels.data(), &m);
    double supportSum = 0;
    int supportCount = 0;
    double peak = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 4; x < w; ++x) {
            supportSum += nominal.at(x, y);
            ++supportCount;
        }
    for (double v : nominal.pixels) peak = std::max(peak, v);
    EXPECT_NEAR(m[int(Metric::MseNominal)], d * d, 1e-15);
    EXPECT_NEAR(m[int(Metric::RelRmsNominal)], d / (supportSum / supportCount), 1e-12);
    EXPECT_NEAR(m[int(Metric::PsnrNominal)], 10 * std::log10(peak * peak / (d * d)), 1e-9);
    MetricValues same{};
    ev.evaluate(nominal.pixels.data(), &same);
    EXPECT_EQ(same[int(Metric::MseNominal)], 0.0);
    EXPECT_TRUE(std::isinf(same[int(Metric::PsnrNominal)]));
    EXPECT_NEAR(same[int(Metric::SsimNominal)], 1.0, 1e-14);
}

TEST(ImageMetrics, ShiftingTheCaustic3PixelsShiftsTheCentroid6Mm) {
    const int w = 40, h = 40;
    const Receiver r = receiver(w, h);  // 2 mm pixels
    Image nominal(w, h), moved(w, h);
    for (int y = 10; y < 20; ++y)
        for (int x = 8; x < 15; ++x) {
            nominal.at(x, y) = 1.0 + 0.1 * x;
            moved.at(x + 3, y) = 1.0 + 0.1 * x;
        }
    const MetricEvaluator ev(r, nominal, nominal, 1e6, 0.01, 1.0);
    MetricValues m{};
    ev.evaluate(moved.pixels.data(), &m);
    EXPECT_NEAR(m[int(Metric::CentroidShiftNominal)], 6.0, 1e-9);
    EXPECT_NEAR(m[int(Metric::CentroidShiftTarget)], 6.0, 1e-9);
}

TEST(ImageMetrics, EfficiencyIsTheShareOfSourceFluxInsideTheTargetSupport) {
    const int w = 20, h = 10;
    const Receiver r = receiver(w, h);  // 4 mm^2 pixels
    Image target(w, h), a(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < 10; ++x) target.at(x, y) = 1.0;
    for (double& v : a.pixels) v = 0.5;              // half the flux inside, half outside
    const double sourceW = 0.5 * w * h * 4.0 / 0.8;  // 80% of the source reaches the receiver
    const MetricEvaluator ev(r, target, target, sourceW, 0.01, 0.0);
    MetricValues m{};
    ev.evaluate(a.pixels.data(), &m);
    EXPECT_NEAR(m[int(Metric::Efficiency)], 0.4, 1e-12);
    EXPECT_NEAR(m[int(Metric::ReceiverFlux)], 0.5 * w * h * 4.0, 1e-9);
    EXPECT_NEAR(m[int(Metric::PeakIrradiance)], 0.5, 1e-15);
}

// Newcombe (1998), "Two-sided confidence intervals for the single proportion", Table I,
// method 3 (Wilson score, no continuity correction).
TEST(Wilson, ReproducesPublishedIntervals) {
    struct Case {
        int k, n;
        double lo, hi;
    } cases[] = {{81, 263, 0.2553, 0.3662},
                 {15, 148, 0.0624, 0.1605},
                 {0, 20, 0.0, 0.1611},
                 {1, 29, 0.0061, 0.1718}};
    for (const Case& c : cases) {
        const Interval i = wilsonInterval(c.k, c.n);
        EXPECT_NEAR(i.lo, c.lo, 5e-5) << c.k << "/" << c.n;
        EXPECT_NEAR(i.hi, c.hi, 5e-5) << c.k << "/" << c.n;
    }
    const Interval all = wilsonInterval(200, 200);
    EXPECT_EQ(all.hi, 1.0);
    EXPECT_NEAR(all.lo, 0.98116, 5e-5);
}

TEST(Statistics, QuantilesInterpolateBetweenOrderStatistics) {
    const std::vector<double> s{1, 2, 3, 4};
    EXPECT_DOUBLE_EQ(quantileSorted(s, 0.0), 1.0);
    EXPECT_DOUBLE_EQ(quantileSorted(s, 0.5), 2.5);
    EXPECT_DOUBLE_EQ(quantileSorted(s, 0.9), 3.7);  // numpy.quantile([1,2,3,4], 0.9)
    EXPECT_DOUBLE_EQ(quantileSorted(s, 1.0), 4.0);
}

TEST(Statistics, PercentilesAreLevelsMostTrialsMeetOrBeat) {
    std::vector<double> v;
    for (int i = 1; i <= 101; ++i) v.push_back(i);  // 1..101
    const MetricSummary lower = summarise(v, Better::Lower, 0);
    EXPECT_DOUBLE_EQ(lower.p90, 91);  // 90% of trials are <= 91
    EXPECT_DOUBLE_EQ(lower.worst, 101);
    const MetricSummary higher = summarise(v, Better::Higher, 0);
    EXPECT_DOUBLE_EQ(higher.p90, 11);  // 90% of trials are >= 11
    EXPECT_DOUBLE_EQ(higher.worst, 1);
    EXPECT_EQ(higher.worstIndex, 0);
    const MetricSummary neither = summarise(v, Better::Neither, 90);
    EXPECT_DOUBLE_EQ(neither.worst, 1);  // farthest from the nominal 90
    EXPECT_DOUBLE_EQ(lower.mean, 51);
    EXPECT_NEAR(lower.std, std::sqrt(101.0 * 102.0 / 12.0), 1e-12);  // sample std of 1..101
}

TEST(Spec, ParsesLimitsAndRejectsTheRest) {
    const Spec a = parseSpec("relrms<=0.1", "", "--spec");
    EXPECT_EQ(a.metric, Metric::RelRmsNominal);
    EXPECT_EQ(a.text, "relrms_nominal<=0.1");
    EXPECT_TRUE(a.passes(0.1));
    EXPECT_FALSE(a.passes(0.1000001));
    EXPECT_FALSE(a.passes(std::nan("")));
    const Spec b = parseSpec(" ssim_target >= 80% ", "", "--spec");
    EXPECT_EQ(b.metric, Metric::SsimTarget);
    EXPECT_DOUBLE_EQ(b.limit, 0.8);
    EXPECT_TRUE(b.passes(0.81));
    EXPECT_FALSE(b.passes(0.79));
    const Spec c = parseSpec("efficiency>=0.5", "", "--spec");
    EXPECT_TRUE(c.passes(0.5));
    EXPECT_FALSE(c.passes(0.49));
    // Only the documented <= and >=: the strict forms are refused, not read as their neighbour.
    for (const char* bad : {"relrms=0.1", "colour<=1", "relrms<=", "relrms<=0.1x", "<=0.1",
                            "relrms<0.1", "efficiency>0.5", "relrms< =0.1", "relrms=<0.1"})
        EXPECT_THROW(parseSpec(bad, "", "--spec"), InputError) << bad;
}

}  // namespace
}  // namespace caustic

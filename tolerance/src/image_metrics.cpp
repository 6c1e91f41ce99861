#include "caustic/image_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "caustic/base/error.h"
#include "separable_filter.h"

namespace caustic {

namespace {

const MetricInfo kMetrics[kMetricCount] = {
    {"relrms_nominal", "relative RMS vs nominal", "", Better::Lower},
    {"mse_nominal", "MSE vs nominal", "(W/mm^2)^2", Better::Lower},
    {"psnr_nominal", "PSNR vs nominal", "dB", Better::Higher},
    {"ssim_nominal", "SSIM vs nominal", "", Better::Higher},
    {"centroid_shift_nominal_mm", "centroid shift vs nominal", "mm", Better::Lower},
    {"relrms_target", "relative RMS vs target", "", Better::Lower},
    {"mse_target", "MSE vs target", "(W/mm^2)^2", Better::Lower},
    {"psnr_target", "PSNR vs target", "dB", Better::Higher},
    {"ssim_target", "SSIM vs target", "", Better::Higher},
    {"centroid_shift_target_mm", "centroid shift vs target", "mm", Better::Lower},
    {"efficiency", "efficiency (flux in target support / source flux)", "", Better::Higher},
    {"peak_irradiance_w_per_mm2", "peak irradiance", "W/mm^2", Better::Neither},
    {"receiver_flux_w", "flux on the receiver", "W", Better::Higher},
    {"surface_rms_error_mm", "surface height error, RMS", "mm", Better::Lower},
    {"surface_max_error_mm", "surface height error, max", "mm", Better::Lower},
};

// Gaussian smoothing of src (w x h) into out, the kernel cut at 4 sigma and renormalised at
// the borders (as image_ops.h's gaussianBlur, which allocates per call: too slow per trial). The
// nominal and every trial go through this one function, so that a zero error reproduces the
// nominal's numbers exactly.
void smoothInto(const double* src, int w, int h, double sigmaPx, double* out) {
    const std::size_t n = std::size_t(w) * h;
    if (!(sigmaPx > 0)) {
        std::copy(src, src + n, out);
        return;
    }
    const int r = std::max(1, static_cast<int>(std::ceil(4.0 * sigmaPx)));
    thread_local std::vector<double> k, tmp;
    k.resize(2 * r + 1);
    double sum = 0;
    for (int i = -r; i <= r; ++i) sum += k[i + r] = std::exp(-0.5 * i * i / (sigmaPx * sigmaPx));
    for (double& v : k) v /= sum;
    tmp.resize(n);
    detail::separableFilter(src, w, h, k.data(), r, tmp.data(), out);
}

Image smoothed(const Image& img, double sigmaPx) {
    Image out(img.width, img.height);
    smoothInto(img.pixels.data(), img.width, img.height, sigmaPx, out.pixels.data());
    return out;
}

double peakOf(const Image& img) {
    double p = 0;
    for (double v : img.pixels) p = std::max(p, v);
    return p;
}

}  // namespace

const MetricInfo& metricInfo(Metric m) {
    const int i = static_cast<int>(m);
    CAUSTIC_CHECK(i >= 0 && i < kMetricCount);
    return kMetrics[i];
}

int findMetric(const std::string& name) {
    struct Alias {
        const char* name;
        Metric m;
    };
    static const Alias aliases[] = {{"relrms", Metric::RelRmsNominal},
                                    {"mse", Metric::MseNominal},
                                    {"psnr", Metric::PsnrNominal},
                                    {"ssim", Metric::SsimNominal},
                                    {"centroid_shift", Metric::CentroidShiftNominal},
                                    {"centroid_shift_nominal", Metric::CentroidShiftNominal},
                                    {"centroid_shift_target", Metric::CentroidShiftTarget},
                                    {"peak", Metric::PeakIrradiance},
                                    {"peak_irradiance", Metric::PeakIrradiance},
                                    {"receiver_flux", Metric::ReceiverFlux},
                                    {"surface_rms_error", Metric::SurfaceRmsError},
                                    {"surface_max_error", Metric::SurfaceMaxError}};
    for (int i = 0; i < kMetricCount; ++i)
        if (name == kMetrics[i].key) return i;
    for (const Alias& a : aliases)
        if (name == a.name) return static_cast<int>(a.m);
    return -1;
}

void irradianceCentroidMm(const double* e, const Receiver& r, double* xMm, double* yMm) {
    double s = 0, sx = 0, sy = 0;
    for (int row = 0; row < r.height; ++row) {
        const double y = r.y1Mm - (row + 0.5) * r.pixelHeightMm();
        double rs = 0, rsx = 0;
        for (int col = 0; col < r.width; ++col) {
            const double v = e[std::size_t(row) * r.width + col];
            rs += v;
            rsx += v * (r.x0Mm + (col + 0.5) * r.pixelWidthMm());
        }
        s += rs;
        sx += rsx;
        sy += rs * y;
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    *xMm = s > 0 ? sx / s : nan;
    *yMm = s > 0 ? sy / s : nan;
}

std::vector<unsigned char> targetSupport(const Image& target, double fraction) {
    const double threshold = fraction * peakOf(target);
    std::vector<unsigned char> s(target.pixels.size());
    for (std::size_t i = 0; i < s.size(); ++i) s[i] = target.pixels[i] > threshold ? 1 : 0;
    return s;
}

ReferenceImage::ReferenceImage(const Image& img, const Image& raw, const Receiver& receiver,
                               const std::vector<unsigned char>& support)
    : image(img), ssim(img, peakOf(img) > 0 ? peakOf(img) : 1.0) {
    CAUSTIC_CHECK_EQ(support.size(), img.pixels.size());
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < support.size(); ++i)
        if (support[i]) {
            sum += img.pixels[i];
            ++count;
        }
    supportMeanWPerMm2 = count > 0 ? sum / double(count) : 0.0;
    peakWPerMm2 = peakOf(img);
    irradianceCentroidMm(raw.pixels.data(), receiver, &centroidXMm, &centroidYMm);
}

MetricEvaluator::MetricEvaluator(const Receiver& receiver, const Image& nominal,
                                 const Image& target, double sourceFluxW, double supportFraction,
                                 double metricBlurPx)
    : receiver_(receiver),
      blurPx_(metricBlurPx),
      support_(targetSupport(target, supportFraction)),
      nominal_(smoothed(nominal, metricBlurPx), nominal, receiver, support_),
      target_(target, target, receiver, support_),
      sourceFluxW_(sourceFluxW) {
    CAUSTIC_CHECK_EQ(nominal.width, receiver.width);
    CAUSTIC_CHECK_EQ(target.width, receiver.width);
    CAUSTIC_CHECK_EQ(nominal.height, receiver.height);
    CAUSTIC_CHECK_EQ(target.height, receiver.height);
}

void MetricEvaluator::compare(const double* a, const SsimLocalStats& stats, double cx, double cy,
                              const ReferenceImage& r, MetricValues* out, int first) const {
    const std::size_t n = r.image.pixels.size();
    double acc = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const double d = a[i] - r.image.pixels[i];
        acc += d * d;
    }
    const double mse = acc / double(n);
    MetricValues& m = *out;
    m[first + 0] = std::sqrt(mse) / r.supportMeanWPerMm2;
    m[first + 1] = mse;
    m[first + 2] = mse > 0 ? 10.0 * std::log10(r.peakWPerMm2 * r.peakWPerMm2 / mse)
                           : std::numeric_limits<double>::infinity();
    m[first + 3] = r.ssim.compare(a, stats);
    m[first + 4] = std::hypot(cx - r.centroidXMm, cy - r.centroidYMm);
}

void MetricEvaluator::evaluate(const double* a, MetricValues* out) const {
    // Per-thread buffers, reused from trial to trial (fresh ones cost page faults).
    thread_local std::vector<double> smoothBuffer;
    smoothBuffer.resize(support_.size());
    smoothInto(a, receiver_.width, receiver_.height, blurPx_, smoothBuffer.data());
    const double* smooth = smoothBuffer.data();
    thread_local SsimLocalStats stats;
    ssimLocalStats(smooth, receiver_.width, receiver_.height, &stats);
    double cx, cy;
    irradianceCentroidMm(a, receiver_, &cx, &cy);
    compare(smooth, stats, cx, cy, nominal_, out, static_cast<int>(Metric::RelRmsNominal));
    compare(smooth, stats, cx, cy, target_, out, static_cast<int>(Metric::RelRmsTarget));
    const std::size_t n = support_.size();
    double inside = 0, total = 0, peak = 0;
    for (std::size_t i = 0; i < n; ++i) {
        total += a[i];
        if (support_[i]) inside += a[i];
        peak = std::max(peak, smooth[i]);
    }
    const double area = receiver_.pixelAreaMm2();
    MetricValues& m = *out;
    m[int(Metric::Efficiency)] = inside * area / sourceFluxW_;
    m[int(Metric::PeakIrradiance)] = peak;
    m[int(Metric::ReceiverFlux)] = total * area;
}

}  // namespace caustic

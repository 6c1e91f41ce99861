// The metrics of one trial's caustic: against the nominal design's caustic, against the
// target, and on its own. Formulas in docs/tolerance.md.
//
// Comparisons use irradiance in W/mm^2: the trial's and the nominal's caustics smoothed by a
// Gaussian of metricBlurPx pixels (so that the sample noise of single pixels is not counted as
// degradation; 0 compares the renders as they are), the target as the design's objective used
// it. a is the trial, r the reference (nominal or target), S the target's support (pixels
// where the target exceeds supportFraction times its peak), means over all pixels unless
// marked:
//   MSE      = mean_i (a_i - r_i)^2                               (W/mm^2)^2
//   relRMS   = sqrt(MSE) / mean_{i in S} r_i                      dimensionless: the RMS error
//              as a share of the reference's mean irradiance inside the pattern
//   PSNR     = 10 log10(max_i r_i^2 / MSE)                        dB (+inf when MSE = 0)
//   SSIM     = ssim.h with L = max_i r_i
//   peak     = max_i a_i                                          W/mm^2
// On the unsmoothed render:
//   centroid shift = |c(a) - c(r)|, c the irradiance-weighted mean pixel centre, mm
//   efficiency  = flux inside S / flux onto the surface from the light
//   receiver flux = sum_i a_i * pixel area, W
//   surface RMS / max error = of the trial's height error on the surface, mm (error_model.h)
#pragma once

#include <array>
#include <string>
#include <vector>

#include "caustic/base/image.h"
#include "caustic/scene/scene.h"
#include "caustic/ssim.h"

namespace caustic {

enum class Metric : int {
    RelRmsNominal,
    MseNominal,
    PsnrNominal,
    SsimNominal,
    CentroidShiftNominal,
    RelRmsTarget,
    MseTarget,
    PsnrTarget,
    SsimTarget,
    CentroidShiftTarget,
    Efficiency,
    PeakIrradiance,
    ReceiverFlux,
    SurfaceRmsError,
    SurfaceMaxError,
    Count
};
inline constexpr int kMetricCount = static_cast<int>(Metric::Count);

enum class Better : int { Lower, Higher, Neither };

struct MetricInfo {
    const char* key;    // column name in trials.csv and key in report.json
    const char* label;  // for people
    const char* unit;   // "" when dimensionless
    Better better;
};

const MetricInfo& metricInfo(Metric m);
inline const MetricInfo& metricInfo(int i) {
    return metricInfo(static_cast<Metric>(i));
}
// The metric whose key (or alias: relrms, mse, psnr, ssim and centroid_shift mean the
// comparison with the nominal design; peak means peak_irradiance) is `name`; -1 if none.
int findMetric(const std::string& name);

using MetricValues = std::array<double, kMetricCount>;

// A reference image with the numbers every comparison with it needs, computed once.
struct ReferenceImage {
    // image: as compared (smoothed where the trials are); raw: for the centroid.
    ReferenceImage(const Image& image, const Image& raw, const Receiver& receiver,
                   const std::vector<unsigned char>& support);
    Image image;
    double supportMeanWPerMm2 = 0, peakWPerMm2 = 0;
    double centroidXMm = 0, centroidYMm = 0;
    SsimReference ssim;
};

// Pixels where `target` exceeds fraction times its peak.
std::vector<unsigned char> targetSupport(const Image& target, double fraction);

// The irradiance-weighted centroid of the pixel centres, mm (NaN for a black image).
void irradianceCentroidMm(const double* irradiance, const Receiver& receiver, double* xMm,
                          double* yMm);

class MetricEvaluator {
  public:
    // nominal: the nominal design's render (unsmoothed). sourceFluxW: the flux the light
    // sends onto the nominal surface (the efficiency's denominator).
    MetricEvaluator(const Receiver& receiver, const Image& nominal, const Image& target,
                    double sourceFluxW, double supportFraction, double metricBlurPx);

    // Every image metric of `irradiance` (width*height values, W/mm^2); the surface error
    // entries are left as they are. Thread-safe.
    void evaluate(const double* irradiance, MetricValues* out) const;

    const ReferenceImage& nominal() const { return nominal_; }
    const ReferenceImage& target() const { return target_; }
    const std::vector<unsigned char>& support() const { return support_; }
    double sourceFluxW() const { return sourceFluxW_; }
    double metricBlurPx() const { return blurPx_; }

  private:
    void compare(const double* smooth, const SsimLocalStats& stats, double centroidXMm,
                 double centroidYMm, const ReferenceImage& r, MetricValues* out, int first) const;
    Receiver receiver_;
    double blurPx_;
    std::vector<unsigned char> support_;
    ReferenceImage nominal_, target_;
    double sourceFluxW_;
};

}  // namespace caustic

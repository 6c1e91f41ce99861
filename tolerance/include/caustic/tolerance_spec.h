// A user's spec limit on one metric, e.g. "relrms<=0.1", "ssim_target >= 0.8",
// "relrms<=10%". A trial passes when its value satisfies the comparison; NaN never passes.
#pragma once

#include <string>

#include "caustic/image_metrics.h"

namespace caustic {

struct Spec {
    enum class Op : int { Le, Ge };
    Metric metric = Metric::RelRmsNominal;
    Op op = Op::Le;
    double limit = 0.1;
    std::string text;  // canonical form, e.g. "relrms_nominal<=0.1"

    bool passes(double value) const;
};

// Parses METRIC OP NUMBER[%] (OP <= or >=; spaces allowed; % divides by 100). Raises
// InputError(file, pointer, ...) naming the accepted forms and metrics otherwise (a strict
// < or > included).
Spec parseSpec(const std::string& text, const std::string& file, const std::string& pointer);

}  // namespace caustic

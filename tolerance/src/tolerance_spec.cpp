#include "caustic/tolerance_spec.h"

#include <charconv>
#include <cmath>

#include "caustic/base/error.h"

namespace caustic {

namespace {

std::string trim(const std::string& s) {
    const auto a = s.find_first_not_of(" \t");
    if (a == std::string::npos) return "";
    const auto b = s.find_last_not_of(" \t");
    return s.substr(a, b - a + 1);
}

std::string shortest(double v) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

}  // namespace

bool Spec::passes(double v) const {
    if (std::isnan(v)) return false;
    switch (op) {
        case Op::Le:
            return v <= limit;
        case Op::Ge:
        default:
            return v >= limit;
    }
}

Spec parseSpec(const std::string& text, const std::string& file, const std::string& pointer) {
    std::string keys;
    for (int i = 0; i < kMetricCount; ++i) keys += (i ? ", " : "") + std::string(metricInfo(i).key);
    const std::string expected =
        "expected METRIC<=LIMIT or METRIC>=LIMIT (e.g. relrms<=0.1, ssim_target>=0.8) with "
        "METRIC one of: relrms, mse, psnr, ssim, centroid_shift (against the nominal), " +
        keys + "; got \"" + text + "\"";
    // Only the documented <= and >=: a strict < or > would read the same on almost every
    // trial and is refused rather than taken as its non-strict neighbour.
    const auto pos = text.find_first_of("<>");
    if (pos == std::string::npos || pos + 1 >= text.size() || text[pos + 1] != '=')
        throw InputError(file, pointer, expected);
    Spec s;
    s.op = text[pos] == '<' ? Spec::Op::Le : Spec::Op::Ge;
    const std::string name = trim(text.substr(0, pos));
    std::string number = trim(text.substr(pos + 2));
    const int m = findMetric(name);
    if (m < 0) throw InputError(file, pointer, expected);
    s.metric = static_cast<Metric>(m);
    bool percent = false;
    if (!number.empty() && number.back() == '%') {
        percent = true;
        number = trim(number.substr(0, number.size() - 1));
    }
    double v = 0;
    const auto r = std::from_chars(number.data(), number.data() + number.size(), v);
    if (number.empty() || r.ec != std::errc() || r.ptr != number.data() + number.size() ||
        !std::isfinite(v))
        throw InputError(file, pointer, expected);
    s.limit = percent ? v / 100.0 : v;
    const char* ops[] = {"<=", ">="};
    s.text = std::string(metricInfo(m).key) + ops[static_cast<int>(s.op)] + shortest(s.limit);
    return s;
}

}  // namespace caustic

#include "number_checks.h"

#include <charconv>
#include <cmath>
#include <cstdlib>

namespace caustic::cli {

namespace {

// Upper ends above this are not worth naming unless a value passes them.
constexpr long long kLargeUpperEnd = 1000000;

}  // namespace

CLI::Validator wholeNumber(long long lo, long long hi) {
    const std::string range = std::to_string(lo) + " to " + std::to_string(hi);
    const std::string atLeast = ">= " + std::to_string(lo);
    const bool nameUpper = hi <= kLargeUpperEnd;
    return CLI::Validator(
        [=](std::string& s) -> std::string {
            long long v = 0;
            const char* end = s.data() + s.size();
            const char* first = s.data() + (!s.empty() && s[0] == '+' ? 1 : 0);
            const auto r = std::from_chars(first, end, v);
            const bool whole = !s.empty() && r.ptr == end &&
                               (r.ec == std::errc() || r.ec == std::errc::result_out_of_range);
            const bool above =
                whole && (r.ec == std::errc::result_out_of_range ? s[0] != '-' : v > hi);
            if (whole && r.ec == std::errc() && v >= lo && v <= hi) return {};
            return "expected a whole number " + (nameUpper || above ? "from " + range : atLeast) +
                   ", got " + s;
        },
        nameUpper ? std::to_string(lo) + ".." + std::to_string(hi) : atLeast);
}

CLI::Validator realNumber(double lo, double hi, bool openLo, const std::string& what) {
    return CLI::Validator(
        [=](std::string& s) -> std::string {
            char* end = nullptr;
            const double v = s.empty() ? NAN : std::strtod(s.c_str(), &end);
            const bool ok = !s.empty() && end == s.c_str() + s.size() && std::isfinite(v) &&
                            (openLo ? v > lo : v >= lo) && v <= hi;
            return ok ? std::string() : "expected " + what + ", got " + s;
        },
        what);
}

}  // namespace caustic::cli

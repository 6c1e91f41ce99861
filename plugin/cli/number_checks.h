// Checks of the commands' numeric options whose refusals read as a person would write them.
// CLI11 puts the option's name in front: "--iterations: expected a whole number >= 1, got -5".
// The checks run on the text before CLI11 converts it, so a word or a fraction given for a
// whole number is refused the same way.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace caustic::cli {

// A whole number in [lo, hi]: "expected a whole number >= 1, got -5" (the upper end is named
// when it is small enough to matter or when the value is above it).
CLI::Validator wholeNumber(long long lo, long long hi);

// A finite number in [lo, hi] (lo itself refused when openLo); `what` says what is expected,
// range included: realNumber(0, 1e6, true, "a thickness in mm > 0") refuses -1 with
// "expected a thickness in mm > 0, got -1".
CLI::Validator realNumber(double lo, double hi, bool openLo, const std::string& what);

}  // namespace caustic::cli

// A scope's wall time added to a running total: where a design's seconds go (design stages'
// split into rendering, derivative passes, blur and subspace maps).
#pragma once

#include <chrono>

namespace caustic {

class ScopeSeconds {
  public:
    explicit ScopeSeconds(double& totalSeconds) : total_(totalSeconds), t0_(Clock::now()) {}
    ~ScopeSeconds() { total_ += std::chrono::duration<double>(Clock::now() - t0_).count(); }
    ScopeSeconds(const ScopeSeconds&) = delete;
    ScopeSeconds& operator=(const ScopeSeconds&) = delete;

  private:
    using Clock = std::chrono::steady_clock;
    double& total_;
    Clock::time_point t0_;
};

}  // namespace caustic

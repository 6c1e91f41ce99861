// A progress line on stderr for long runs: bar, counts, rate, ETA and a free-text status.
// On a terminal it redraws one line (at most 10 times a second); otherwise it prints a line
// every `logSeconds` so that logs stay readable.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace caustic::cli {

class ProgressBar {
  public:
    // startDone: units a resumed run had done before this process; the bar starts there (no
    // update below it is drawn), and its rate and ETA count only the units done since.
    ProgressBar(std::string label, std::int64_t total, bool enabled = true, double logSeconds = 10,
                std::int64_t startDone = 0);
    // done: units finished so far; status: extra text (e.g. "mse 1.2e-6 best 1.1e-6").
    void update(std::int64_t done, const std::string& status);
    // The last line of a run that did all its units (drawn at 100%).
    void finish(const std::string& status);
    // The last line of a run that ended early, at `done` units: drawn at that share, with
    // "stopped at 37%: why" before the status (why: "wall-time budget", "signal 2").
    void stop(std::int64_t done, const std::string& why, const std::string& status);

  private:
    void draw(std::int64_t done, const std::string& status, bool final);
    std::string label_;
    std::int64_t total_, startDone_;
    bool enabled_, tty_;
    double logSeconds_;
    std::chrono::steady_clock::time_point start_, lastDraw_;
    bool drawn_ = false;
};

}  // namespace caustic::cli

#include "progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace caustic::cli {

namespace {
std::string clock(double s) {
    if (!(s >= 0) || s > 1e7) return "--:--";
    const long t = static_cast<long>(s + 0.5);
    char buf[32];
    if (t >= 3600)
        std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
    else
        std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
    return buf;
}
}  // namespace

ProgressBar::ProgressBar(std::string label, std::int64_t total, bool enabled, double logSeconds,
                         std::int64_t startDone)
    : label_(std::move(label)),
      total_(std::max<std::int64_t>(1, total)),
      startDone_(std::clamp<std::int64_t>(startDone, 0, total_)),
      enabled_(enabled),
      tty_(::isatty(STDERR_FILENO) == 1),
      logSeconds_(logSeconds),
      start_(std::chrono::steady_clock::now()),
      lastDraw_(start_) {}

void ProgressBar::update(std::int64_t done, const std::string& status) {
    if (!enabled_ || done < startDone_) return;  // a resumed run catching up: not news
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - lastDraw_).count();
    if (drawn_ && since < (tty_ ? 0.1 : logSeconds_)) return;
    lastDraw_ = now;
    draw(done, status, false);
}

void ProgressBar::finish(const std::string& status) {
    if (!enabled_) return;
    draw(total_, status, true);
}

void ProgressBar::stop(std::int64_t done, const std::string& why, const std::string& status) {
    if (!enabled_) return;
    done = std::clamp<std::int64_t>(done, 0, total_);
    // Whole percent, rounded down: a run stopped short of its end never reads 100%.
    char line[96];
    std::snprintf(line, sizeof line,
                  "stopped at %lld%%: ", static_cast<long long>(done * 100 / total_));
    draw(done, line + why + "; " + status, true);
}

void ProgressBar::draw(std::int64_t done, const std::string& status, bool final) {
    drawn_ = true;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double frac = std::min(1.0, double(done) / double(total_));
    // The percentage shown, rounded down like the bar (printf's rounding would show 100% at
    // 99.6%).
    const double shownPercent = std::floor(100 * frac);
    const double rate =
        elapsed > 0 ? double(std::max<std::int64_t>(0, done - startDone_)) / elapsed : 0;
    const double eta = rate > 0 ? double(total_ - done) / rate : -1;
    constexpr int kWidth = 24;
    const int fill = static_cast<int>(frac * kWidth);
    std::string bar(fill, '#');
    bar.resize(kWidth, '.');
    char line[512];
    std::snprintf(line, sizeof line, "%s [%s] %3.0f%% %lld/%lld  %s  %.0f/s  %s %s", label_.c_str(),
                  bar.c_str(), shownPercent, static_cast<long long>(done),
                  static_cast<long long>(total_), status.c_str(), rate, final ? "took" : "ETA",
                  clock(final ? elapsed : eta).c_str());
    if (tty_)
        std::fprintf(stderr, "\r%s\033[K%s", line, final ? "\n" : "");
    else
        std::fprintf(stderr, "%s\n", line);
    std::fflush(stderr);
}

}  // namespace caustic::cli

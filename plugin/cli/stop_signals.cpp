#include "stop_signals.h"

#include <csignal>

namespace caustic::cli {

namespace {

volatile std::sig_atomic_t gSignal = 0;
struct sigaction gPreviousInt, gPreviousTerm;

void onSignal(int sig) {
    gSignal = sig;  // SA_RESETHAND has put the default action back: a second signal ends us
}

}  // namespace

StopSignals::StopSignals() {
    gSignal = 0;
    struct sigaction sa {};
    sa.sa_handler = onSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND | SA_RESTART;
    sigaction(SIGINT, &sa, &gPreviousInt);
    sigaction(SIGTERM, &sa, &gPreviousTerm);
}

StopSignals::~StopSignals() {
    sigaction(SIGINT, &gPreviousInt, nullptr);
    sigaction(SIGTERM, &gPreviousTerm, nullptr);
}

bool StopSignals::requested() {
    return gSignal != 0;
}

int StopSignals::signal() {
    return gSignal;
}

int StopSignals::exitCode() {
    return 128 + gSignal;
}

}  // namespace caustic::cli

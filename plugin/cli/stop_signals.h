// SIGINT (Ctrl-C) and SIGTERM while a long command runs: the first one asks the run to stop at
// its next safe point (the tolerance study: after the batch of trials it is rendering, where
// it writes its checkpoint); a second one ends the process at once, as if no handler were
// installed. Commands poll requested() and, once stopped, exit with exitCode().
#pragma once

namespace caustic::cli {

class StopSignals {
  public:
    StopSignals();   // installs the handlers (one StopSignals at a time)
    ~StopSignals();  // puts the previous ones back
    StopSignals(const StopSignals&) = delete;
    StopSignals& operator=(const StopSignals&) = delete;

    static bool requested();  // a signal has arrived since construction
    static int signal();      // which one (0: none)
    static int exitCode();    // 128 + the signal's number: 130 for SIGINT, 143 for SIGTERM
};

}  // namespace caustic::cli

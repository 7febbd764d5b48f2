#pragma once
// A graceful stop on SIGINT and SIGTERM, for runs that can end cleanly part-way: the sweep
// driver (which keeps its finished points for --resume) and the Python module (which turns
// the stop into the interpreter's KeyboardInterrupt once the run has unwound).
//
// While a StopOnSignal is alive, SIGINT and SIGTERM only record the signal; long runs poll
// stop_requested() (one relaxed atomic load) and end within a step. A second signal takes
// the default action (SA_RESETHAND): it stops at once. The destructor puts back the handlers
// that were there before (SIG_DFL for the command line, the interpreter's own in Python).
#include <signal.h>

#include <stdexcept>

namespace tether::sweep {

class StopOnSignal {
 public:
  StopOnSignal();  // clears a stop recorded by an earlier run
  ~StopOnSignal();
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

// Whether a signal (or request_stop) has asked the current run to stop, and which signal (0: none).
bool stop_requested();
int stop_signal();
// As if `sig` had arrived: e.g. a progress callback that failed stops the sweep.
void request_stop(int sig);

// Thrown by a run that stopped on request before it finished; it has written nothing.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws Interrupted if a stop was requested: a single run's progress callback calls it after
// each step, so that the analysis unwinds within a step (never inside an OpenMP region).
void throw_if_stopped();

}  // namespace tether::sweep

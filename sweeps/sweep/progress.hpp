#pragma once
// Progress of a sweep on stderr: a bar with points done, rate and ETA when stderr is a
// terminal; otherwise one log line per completed work unit (a point, or a continuation
// chain). Quiet prints nothing. Not thread-safe: callers serialise.
#include <chrono>
#include <cstddef>
#include <string>

namespace tether::sweep {

class Progress {
 public:
  // total: points this process is responsible for; already: of those, done before (resume).
  Progress(std::size_t total, std::size_t already, bool quiet, std::string prefix);
  void point_done(bool ok);
  // A unit finished: `what` describes it (e.g. "point 12 (orbit.eccentricity = 0.04): ok").
  void unit_done(const std::string& what);
  void finish();  // ends the bar's line
  double elapsed() const;
  std::size_t computed() const { return computed_; }
  std::size_t failed() const { return failed_; }

 private:
  std::string rate_and_eta() const;
  void draw(bool force);

  std::size_t total_, already_, computed_ = 0, failed_ = 0;
  bool quiet_, bar_;
  std::string prefix_;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

// Progress of one long integration on stderr, in simulated time: silent for the first 10 s
// of wall time (short runs say nothing), then a line "t = ... of ... s (..%), elapsed,
// ETA" redrawn every second on a terminal, or logged every 10 s otherwise.
class TimeProgress {
 public:
  TimeProgress(double t_begin, double t_end, bool quiet, std::string prefix);
  void update(double t);
  void finish();  // ends the terminal line, if one was drawn

 private:
  double t_begin_, t_end_;
  double log_every_ = 10.0;  // [s] of wall time
  bool quiet_, bar_, drawn_ = false;
  std::string prefix_;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace tether::sweep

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

}  // namespace tether::sweep

#include "progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace tether::sweep {

namespace {
std::string duration_text(double s) {
  if (!std::isfinite(s)) return "?";
  char buf[32];
  const long t = std::lround(s);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}
}  // namespace

Progress::Progress(std::size_t total, std::size_t already, bool quiet, std::string prefix)
    : total_(total), already_(already), quiet_(quiet), bar_(!quiet && ::isatty(STDERR_FILENO)),
      prefix_(std::move(prefix)), start_(std::chrono::steady_clock::now()), last_draw_(start_) {
  draw(true);
}

double Progress::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::string Progress::rate_and_eta() const {
  const double t = elapsed();
  const double rate = t > 0.0 ? static_cast<double>(computed_) / t : 0.0;  // points per second
  const double left = static_cast<double>(total_ - already_ - computed_);
  char buf[96];
  std::snprintf(buf, sizeof buf, rate * 60.0 < 100.0 ? "%.2g points/min, ETA %s" : "%.0f points/min, ETA %s", rate * 60.0,
                duration_text(rate > 0.0 ? left / rate : (left == 0.0 ? 0.0 : NAN)).c_str());
  return buf;
}

void Progress::draw(bool force) {
  if (!bar_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const std::size_t done = already_ + computed_;
  constexpr int width = 30;
  const int filled = total_ ? static_cast<int>(width * done / total_) : width;
  std::string bar(static_cast<std::size_t>(filled), '=');
  bar += std::string(static_cast<std::size_t>(width - filled), ' ');
  std::fprintf(stderr, "\r%s[%s] %zu/%zu points%s, %s  ", prefix_.c_str(), bar.c_str(), done, total_,
               failed_ ? (" (" + std::to_string(failed_) + " failed)").c_str() : "", rate_and_eta().c_str());
  std::fflush(stderr);
}

void Progress::point_done(bool ok) {
  ++computed_;
  if (!ok) ++failed_;
  draw(already_ + computed_ == total_);
}

void Progress::unit_done(const std::string& what) {
  if (quiet_ || bar_) return;
  std::fprintf(stderr, "%s%zu/%zu points done; %s; %s\n", prefix_.c_str(), already_ + computed_, total_, what.c_str(),
               rate_and_eta().c_str());
  std::fflush(stderr);
}

void Progress::finish() {
  if (!bar_) return;
  draw(true);
  std::fprintf(stderr, "\n");
}

TimeProgress::TimeProgress(double t_begin, double t_end, bool quiet, std::string prefix)
    : t_begin_(t_begin), t_end_(t_end), quiet_(quiet), bar_(!quiet && ::isatty(STDERR_FILENO)),
      prefix_(std::move(prefix)), start_(std::chrono::steady_clock::now()), last_draw_(start_) {
  // Test hook: TETHER_PROGRESS_SECONDS shortens the initial silence and the log interval.
  const char* seconds = std::getenv("TETHER_PROGRESS_SECONDS");
  if (seconds && std::atof(seconds) > 0.0) log_every_ = std::atof(seconds);
}

void TimeProgress::update(double t) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (elapsed < log_every_ || now - last_draw_ < std::chrono::duration<double>(bar_ ? 1.0 : log_every_)) return;
  last_draw_ = now;
  const double fraction = t_end_ > t_begin_ ? (t - t_begin_) / (t_end_ - t_begin_) : 1.0;
  std::fprintf(stderr, "%s%st = %.6g of %.6g s (%.1f%%), %s elapsed, ETA %s%s", bar_ ? "\r" : "", prefix_.c_str(), t,
               t_end_, 100.0 * fraction, duration_text(elapsed).c_str(),
               duration_text(fraction > 0.0 ? elapsed * (1.0 - fraction) / fraction : NAN).c_str(), bar_ ? "  " : "\n");
  std::fflush(stderr);
  drawn_ = true;
}

void TimeProgress::finish() {
  if (bar_ && drawn_) std::fprintf(stderr, "\n");
}

}  // namespace tether::sweep

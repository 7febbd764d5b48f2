#include "interrupt.hpp"

#include <atomic>
#include <string>

namespace tether::sweep {

namespace {

std::atomic<int> stop{0};  // lock-free, so safe to store from a signal handler
static_assert(std::atomic<int>::is_always_lock_free);

void on_signal(int sig) { stop.store(sig, std::memory_order_relaxed); }

}  // namespace

StopOnSignal::StopOnSignal() {
  stop.store(0, std::memory_order_relaxed);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // a second signal takes the default action: stop at once
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
}

StopOnSignal::~StopOnSignal() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

bool stop_requested() { return stop.load(std::memory_order_relaxed) != 0; }
int stop_signal() { return stop.load(std::memory_order_relaxed); }
void request_stop(int sig) { stop.store(sig, std::memory_order_relaxed); }

void throw_if_stopped() {
  if (stop_requested()) throw Interrupted("interrupted by signal " + std::to_string(stop_signal()));
}

}  // namespace tether::sweep

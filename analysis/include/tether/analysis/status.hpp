#pragma once
// Outcome of an analysis algorithm. Every result struct in tether::analysis carries a
// `status` and a human-readable `message`; algorithms never throw for numerical trouble
// (an integration failure, too few section crossings) and never print.
#include <cstdio>
#include <functional>
#include <iomanip>
#include <sstream>
#include <string>
#include <string_view>

namespace tether::analysis {

enum class Status {
  ok,                  // the result is complete
  integration_failed,  // the integrator raised IntegrationError; `message` holds its text
  not_converged,       // the algorithm ran out of time or iterations (e.g. fewer crossings than asked
                       // for before t_max, an error estimate above the requested tolerance)
  invalid_argument,    // an option or input was out of range; `message` names it, its value and the range
  equilibrium,         // the fixed point found is an equilibrium (the flow vanishes there), not a
                       // periodic orbit (periodic_orbit.hpp)
};

inline std::string_view to_string(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::integration_failed: return "integration_failed";
    case Status::not_converged: return "not_converged";
    case Status::invalid_argument: return "invalid_argument";
    case Status::equilibrium: return "equilibrium";
  }
  return "unknown";
}

// Called with the integration time after each step of a long analysis, so that the caller
// (the command line) can show progress; the algorithm itself never prints. Empty: no calls.
using ProgressCallback = std::function<void(double t)>;

namespace detail {
// A number for a message, as printf's %g (six significant digits): "3.2e-12", "0.5",
// "5500", where std::to_string would print "0.000000" for a small residual.
inline std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

// "key = value is outside range": the boundary-validation message of style.md.
template <class T>
std::string describe(const char* key, T value, const char* range) {
  std::ostringstream out;
  out << key << " = " << std::setprecision(10) << value << " is outside " << range;
  return out.str();
}

// Marks a result rejected for its arguments and returns it: how every analysis entry point
// answers bad input, with a message naming the value.
template <class Result>
Result rejected(Result& result, std::string message) {
  result.status = Status::invalid_argument;
  result.message = std::move(message);
  return result;
}

// Marks a result whose integration stopped (IntegrationError's message says when and why).
template <class Result>
void mark_integration_failed(Result& result, std::string message) {
  result.status = Status::integration_failed;
  result.message = std::move(message);
}

// "what size N differs from the system dimension D", or empty when they agree.
inline std::string size_mismatch(const char* what, long long size, long long dimension) {
  if (size == dimension) return {};
  return std::string(what) + " size " + std::to_string(size) + " differs from the system dimension " +
         std::to_string(dimension);
}

}  // namespace detail

}  // namespace tether::analysis

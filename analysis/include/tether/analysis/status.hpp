#pragma once
// Outcome of an analysis algorithm. Every result struct in tether::analysis carries a
// `status` and a human-readable `message`; algorithms never throw for numerical trouble
// (an integration failure, too few section crossings) and never print.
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
};

inline std::string_view to_string(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::integration_failed: return "integration_failed";
    case Status::not_converged: return "not_converged";
    case Status::invalid_argument: return "invalid_argument";
  }
  return "unknown";
}

namespace detail {
// "key = value is outside range": the boundary-validation message of style.md.
template <class T>
std::string describe(const char* key, T value, const char* range) {
  std::ostringstream out;
  out << key << " = " << std::setprecision(10) << value << " is outside " << range;
  return out.str();
}
}  // namespace detail

}  // namespace tether::analysis

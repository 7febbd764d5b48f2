#include "options.hpp"

#include "tether/case.hpp"

namespace tether::cli {

long long integer_option(const std::string& what, const std::string& text, long long min, long long max) {
  long long v = 0;
  if (!parse_integer(text, v) || v < min || v > max)
    throw UsageError(what + " = " + text + " is not allowed: expected an integer in [" + std::to_string(min) + ", " +
                     std::to_string(max) + "]");
  return v;
}

double real_option(const std::string& what, const std::string& text) {
  double v = 0.0;
  if (!parse_real(text, v)) throw UsageError(what + " = " + text + " is not allowed: expected a finite number");
  return v;
}

}  // namespace tether::cli

#pragma once
// Periods of sampled signals from interpolated zero crossings (the paper's Fig. 4 method:
// the lateral period from x = l sin θ, the longitudinal period from the stretch).
#include <cstddef>
#include <optional>
#include <vector>

namespace tether {

// Times where y crosses `level` upward, by linear interpolation between samples.
inline std::vector<double> upward_crossings(const std::vector<double>& t, const std::vector<double>& y,
                                            double level = 0.0) {
  std::vector<double> out;
  for (std::size_t i = 1; i < y.size() && i < t.size(); ++i) {
    const double a = y[i - 1] - level, b = y[i] - level;
    if (a < 0.0 && b >= 0.0) out.push_back(t[i - 1] + (t[i] - t[i - 1]) * (-a) / (b - a));
  }
  return out;
}

// Mean period over the crossings, (last − first)/(count − 1); empty with fewer than two.
inline std::optional<double> mean_period(const std::vector<double>& crossings) {
  if (crossings.size() < 2) return std::nullopt;
  return (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

// Central-difference derivative of a sampled signal (one-sided at the ends). Differentiating
// separates a fast oscillation from a slow drift of similar amplitude: it scales each
// component by its frequency, which is how the longitudinal period is read under the slow
// pitch-coupled stretch.
inline std::vector<double> derivative(const std::vector<double>& t, const std::vector<double>& y) {
  const std::size_t n = y.size();
  std::vector<double> d(n, 0.0);
  if (n < 2) return d;
  d[0] = (y[1] - y[0]) / (t[1] - t[0]);
  d[n - 1] = (y[n - 1] - y[n - 2]) / (t[n - 1] - t[n - 2]);
  for (std::size_t i = 1; i + 1 < n; ++i) d[i] = (y[i + 1] - y[i - 1]) / (t[i + 1] - t[i - 1]);
  return d;
}

}  // namespace tether

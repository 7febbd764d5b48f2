// `tether poincare` and `tether lyapunov` end to end on a tiny reduced case: they run and
// write the HDF5 layout of architecture.md with units and dimension scales.
#include <H5Cpp.h>
#include <catch2/catch.hpp>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "../support/tether_command.hpp"

namespace {

using tether::testing::read_doubles;
using tether::testing::read_string_attribute;
using tether::testing::temp_path;

int run(const std::string& args) { return tether::testing::run_tether(args).status; }

std::string units(H5::H5File& f, const std::string& path) {
  H5::DataSet ds = f.openDataSet(path);
  return tether::testing::read_string_attribute(ds, "units");
}

const std::string tiny = "--model.type=reduced --orbit.eccentricity=0.1 --initial.pitch=0.05 --integrator.rtol=1e-8 "
                         "--integrator.atol=1e-8 --analysis.transient_orbits=2 ";

}  // namespace

TEST_CASE("tether poincare writes the perigee section with units", "[cli][poincare]") {
  const std::string out = temp_path("poincare.h5");
  std::filesystem::remove(out);
  REQUIRE(run("poincare " + tiny + "--analysis.samples=5 -o " + out) == 0);
  H5::H5File f(out, H5F_ACC_RDONLY);
  const std::vector<double> time = read_doubles(f, "/poincare/time");
  REQUIRE(time.size() == 5);
  const std::vector<double> nu = read_doubles(f, "/poincare/true_anomaly");
  for (std::size_t i = 0; i < 5; ++i) CHECK(std::abs(nu[i] - 2 * M_PI * (i + 3)) < 1e-9);  // after 2 transient passages
  CHECK(units(f, "/poincare/time") == "s");
  CHECK(units(f, "/poincare/pitch") == "rad");
  CHECK(units(f, "/poincare/pitch_rate") == "rad/s");
  CHECK(units(f, "/poincare/true_anomaly") == "rad");
  CHECK(f.nameExists("/poincare/state"));
  CHECK(f.nameExists("/poincare/crossing"));
  CHECK(f.openDataSet("/poincare/pitch").attrExists("DIMENSION_LIST"));
  std::filesystem::remove(out);
}

TEST_CASE("tether lyapunov writes both methods, histories and per-orbit values", "[cli][lyapunov]") {
  const std::string out = temp_path("lyapunov.h5");
  std::filesystem::remove(out);
  // 5 orbits of 6280 s, renormalised every 1/20 orbit; all 5 exponents.
  REQUIRE(run("lyapunov " + tiny + "--analysis.lyapunov_time=31400 -o " + out) == 0);
  H5::H5File f(out, H5F_ACC_RDONLY);
  CHECK(read_doubles(f, "/lyapunov/exponents").size() == 5);
  CHECK(read_doubles(f, "/lyapunov/two_trajectory/exponents").size() == 1);
  for (const char* name : {"exponents", "errors", "history"}) {
    CHECK(units(f, std::string("/lyapunov/") + name) == "1/s");
    CHECK(units(f, std::string("/lyapunov/two_trajectory/") + name) == "1/s");
  }
  CHECK(units(f, "/lyapunov/exponents_per_orbit") == "1/orbit");
  CHECK(units(f, "/lyapunov/history_time") == "s");
  CHECK(f.openDataSet("/lyapunov/history").attrExists("DIMENSION_LIST"));
  // per orbit = 1/s × orbital period
  const double T = [&] {
    H5::Group g = f.openGroup("/lyapunov");
    double v = 0.0;
    g.openAttribute("orbital_period").read(H5::PredType::NATIVE_DOUBLE, &v);
    return v;
  }();
  const std::vector<double> a = read_doubles(f, "/lyapunov/exponents"), b = read_doubles(f, "/lyapunov/exponents_per_orbit");
  CHECK(std::abs(b[0] - a[0] * T) < 1e-12 * std::abs(b[0]) + 1e-300);
  {
    H5::Group pair = f.openGroup("/lyapunov/two_trajectory");
    CHECK_THAT(read_string_attribute(pair, "message"), Catch::Contains("; separation d0 = "));
  }
  f.close();
  std::filesystem::remove(out);
  // analysis.separation sets the two trajectories' start distance, which the message reports.
  REQUIRE(run("lyapunov " + tiny + "--analysis.lyapunov_time=31400 --analysis.separation=1e-05 -o " + out) == 0);
  {
    H5::H5File g(out, H5F_ACC_RDONLY);
    H5::Group pair = g.openGroup("/lyapunov/two_trajectory");
    CHECK_THAT(read_string_attribute(pair, "message"), Catch::Contains("; separation d0 = 1e-05"));
  }
  std::filesystem::remove(out);
  // More exponents than states is bad input (exit status 2), before any computation.
  CHECK(run("lyapunov " + tiny + "--analysis.exponents=6 -o " + out) == 2);
  CHECK_FALSE(std::filesystem::exists(out));
}

namespace {
// Largest |Δθ| over the section points of `case_file` at `values` (all regular), between the
// case with `options` and the reference, the case with `reference`; every point must be ok and
// finite.
double case_tolerance_error(const std::string& case_file, const std::string& values, const std::string& options,
                            const std::string& reference, std::size_t points, std::size_t samples) {
  const std::string ini = std::string(TETHER_SOURCE_DIR) + "/sweeps/cases/" + case_file;
  const std::string common = " --analysis.values=" + values + " ";
  const std::string loose = temp_path("case-tolerance.h5"), tight = temp_path("reference-tolerance.h5");
  REQUIRE(run("bifurcation " + ini + common + options + " --force -o " + loose) == 0);
  REQUIRE(run("bifurcation " + ini + common + reference + " --force -o " + tight) == 0);
  H5::H5File a(loose, H5F_ACC_RDONLY), b(tight, H5F_ACC_RDONLY);
  const std::vector<double> p = read_doubles(a, "/bifurcation/pitch"), q = read_doubles(b, "/bifurcation/pitch");
  REQUIRE(p.size() == points * samples);
  REQUIRE(q.size() == p.size());
  for (H5::H5File* f : {&a, &b}) {  // every point ok, so no NaN padding below
    for (const double status : read_doubles(*f, "/bifurcation/status")) CHECK(status == 0.0);
  }
  double worst = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    REQUIRE(std::isfinite(p[i]));
    REQUIRE(std::isfinite(q[i]));
    worst = std::max(worst, std::abs(p[i] - q[i]));
  }
  std::filesystem::remove(loose);
  std::filesystem::remove(tight);
  return worst;
}
}  // namespace

// Requirement for both Fig. 14 cases: 1e-6 rad, 4 orders below one pixel (2π/1000 rad) of the
// diagram. The points tested are regular (the first tumbling e is 0.314-0.316), so runs at
// two tolerances must agree there; in the chaotic range no tolerance gives pointwise agreement.
TEST_CASE("Fig. 14 case: its tolerance puts the regular section points within 1e-6 rad of a 1e-11 run",
          "[cli][bifurcation]") {
  // Reduced model, the whole 50 + 100 passages. Measured: 5.7e-8; at rtol 1e-5, 1.4e-6.
  const double worst = case_tolerance_error("fig14_bifurcation.ini", "0.05,0.15,0.25,0.30", "",
                                            "--integrator.rtol=1e-11 --integrator.atol=1e-11", 4, 100);
  INFO("max |Δθ| between the case's tolerance and 1e-11: " << worst << " rad");
  CHECK(worst < 1e-6);
}

TEST_CASE("Fig. 14 full-model case: its regular section points are within 1e-6 rad of a 1e-8 dopri5 run",
          "[cli][bifurcation]") {
  // Full n = 20 model, shortened to 5 + 20 passages (the whole diagram is an 11 min
  // benchmark), the case's lsrk134 at 1e-4 against dopri5, a second method, at 1e-8. The step is
  // stability-limited on these points, so the loose tolerance costs no accuracy. Measured:
  // 6.0e-11 (at 1e-5, 6.1e-11; dopri5 at 1e-5, 8.8e-13; results/BENCHMARKS.md, "The tolerance of
  // the chaotic points").
  const std::string passages = "--analysis.transient_orbits=5 --analysis.samples=20";
  const std::string reference = passages + " --integrator.stepper=dopri5 --integrator.rtol=1e-8 --integrator.atol=1e-8";
  const double worst = case_tolerance_error("fig14_bifurcation_full.ini", "0.05,0.15,0.25", passages, reference, 3, 20);
  INFO("max |Δθ| between the case and dopri5 at 1e-8: " << worst << " rad");
  CHECK(worst < 1e-6);
}

TEST_CASE("Fig. 14 full-model case with RODAS at 1e-6: regular points within 1e-6 rad of a 1e-8 dopri5 run",
          "[cli][bifurcation][rosenbrock]") {
  // The stiff method's step is set by accuracy, so its tolerance matters, unlike dopri5's at
  // these points: 1e-6 is the loosest decade that meets the requirement (measured: 7.4e-7 rad
  // at worst over the three points; at e = 0.05 alone 2.5e-7, where 1e-5 gives 6.4e-6).
  const std::string passages = "--analysis.transient_orbits=5 --analysis.samples=20";
  const double worst = case_tolerance_error(
      "fig14_bifurcation_full.ini", "0.05,0.15,0.25",
      passages + " --integrator.stepper=rodas --integrator.rtol=1e-6 --integrator.atol=1e-6",
      passages + " --integrator.stepper=dopri5 --integrator.rtol=1e-8 --integrator.atol=1e-8", 3, 20);
  INFO("max |Δθ| between RODAS at 1e-6 and dopri5 at 1e-8: " << worst << " rad");
  CHECK(worst < 1e-6);
}

TEST_CASE("tether lyapunov --analysis.ensemble: M = 1 is the plain run, any thread count gives the same starts, and "
          "a regular libration has λ1 ≈ 0 in every start",
          "[cli][lyapunov][ensemble]") {
  // A small libration on a circular orbit: regular, λ1 = 0. The finite-time estimate decays
  // like ln(c t)/t (tangent vectors grow linearly): measured 0.54 per orbit after 10 orbits
  // and 0.134 after 40, so 40 orbits of 5492 s, clear of the chaos threshold of 0.5 per orbit;
  // the largest exponent only.
  const std::string regular = "lyapunov --model.type=reduced --orbit.eccentricity=0 --initial.pitch=0.05 "
                              "--analysis.transient_orbits=0 --analysis.lyapunov_time=219680 --analysis.exponents=1 ";
  const std::string plain = temp_path("ensemble-plain.h5"), one = temp_path("ensemble-1.h5"),
                    serial = temp_path("ensemble-6-serial.h5"), parallel = temp_path("ensemble-6-parallel.h5");
  REQUIRE(run(regular + "--force -o " + plain) == 0);
  REQUIRE(run(regular + "--analysis.ensemble=1 --force -o " + one) == 0);
  REQUIRE(run(regular + "--analysis.ensemble=6 --threads 1 --force -o " + serial) == 0);
  REQUIRE(run(regular + "--analysis.ensemble=6 --threads 2 --force -o " + parallel) == 0);
  H5::H5File a(plain, H5F_ACC_RDONLY), b(one, H5F_ACC_RDONLY), c(serial, H5F_ACC_RDONLY), d(parallel, H5F_ACC_RDONLY);
  for (const char* name : {"/lyapunov/exponents", "/lyapunov/errors", "/lyapunov/history",
                           "/lyapunov/two_trajectory/exponents", "/lyapunov/two_trajectory/history"}) {
    INFO(name);
    CHECK(read_doubles(b, name) == read_doubles(a, name));  // bit for bit
    CHECK(read_doubles(c, name) == read_doubles(a, name));  // start 0 is the plain run
  }
  CHECK_FALSE(b.nameExists("/lyapunov/ensemble"));
  for (const char* name : {"exponents", "errors", "initial_pitch", "initial_pitch_rate", "mean", "standard_error",
                           "standard_deviation", "min", "max"}) {
    INFO(name);
    const std::string path = std::string("/lyapunov/ensemble/") + name;
    CHECK(read_doubles(d, path) == read_doubles(c, path));
  }
  CHECK(units(c, "/lyapunov/ensemble/exponents") == "1/s");
  CHECK(units(c, "/lyapunov/ensemble/standard_error") == "1/s");
  CHECK(units(c, "/lyapunov/ensemble/initial_pitch") == "rad");
  CHECK(units(c, "/lyapunov/ensemble/initial_pitch_rate") == "rad/s");
  CHECK(c.openDataSet("/lyapunov/ensemble/exponents").attrExists("DIMENSION_LIST"));

  const std::vector<double> lambda = read_doubles(c, "/lyapunov/ensemble/exponents");
  const std::vector<double> pitch = read_doubles(c, "/lyapunov/ensemble/initial_pitch");
  REQUIRE(lambda.size() == 6);
  CHECK(lambda[0] == read_doubles(a, "/lyapunov/exponents")[0]);
  CHECK(pitch[0] == 0.05);
  const double T = 5492.3;  // s, the 350 km circular orbit
  for (std::size_t m = 0; m < 6; ++m) {
    INFO("start " << m << ": pitch " << pitch[m] << ", λ1 = " << lambda[m] * T << " per orbit");
    CHECK(std::abs(pitch[m] - 0.05) <= 1e-4 * (1 + 1e-12));  // the default radius
    CHECK(std::abs(lambda[m]) * T < 0.5);  // regular: below the chaos threshold of 0.5 per orbit
  }
  const double sd = read_doubles(c, "/lyapunov/ensemble/standard_deviation")[0];
  const double mean = read_doubles(c, "/lyapunov/ensemble/mean")[0];
  INFO("mean " << mean * T << ", sd " << sd * T << " per orbit");
  CHECK(sd * T < 1e-3);  // neighbouring tori: nearly the same estimate (measured 1.1e-5 per orbit)
  for (const std::string& f : {plain, one, serial, parallel}) std::filesystem::remove(f);
}

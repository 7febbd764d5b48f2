// The work counters as users meet them: attributes of each result group (64-bit integers,
// unit "1") and the same numbers in the command's summary line, for simulate, poincare,
// lyapunov and bifurcation (per point, beside /bifurcation/status, and in total).
#include <H5Cpp.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include "../support/tether_command.hpp"

using Catch::Matchers::Contains;

namespace {

using tether::testing::read_string_attribute;
using tether::testing::run_tether;
using tether::testing::temp_path;

struct Counts {
  std::int64_t rhs_calls, accepted_steps, rejected_steps, jacobian_evaluations, factorisations;
};

std::int64_t count_attribute(H5::H5Object& object, const std::string& name) {
  REQUIRE(object.attrExists(name));
  H5::Attribute a = object.openAttribute(name);
  CHECK(a.getTypeClass() == H5T_INTEGER);
  CHECK(a.getDataType().getSize() == 8);
  std::int64_t v = -1;
  a.read(H5::PredType::NATIVE_INT64, &v);
  CHECK(read_string_attribute(object, name + ".units") == "1");
  return v;
}

Counts group_counts(const std::string& file, const std::string& group) {
  H5::H5File f(file, H5F_ACC_RDONLY);
  H5::Group g = f.openGroup(group);
  return {count_attribute(g, "rhs_calls"), count_attribute(g, "accepted_steps"), count_attribute(g, "rejected_steps"),
          count_attribute(g, "jacobian_evaluations"), count_attribute(g, "factorisations")};
}

std::vector<std::int64_t> count_dataset(const std::string& file, const std::string& path) {
  H5::H5File f(file, H5F_ACC_RDONLY);
  H5::DataSet ds = f.openDataSet(path);
  CHECK(read_string_attribute(ds, "units") == "1");
  std::vector<std::int64_t> v(static_cast<std::size_t>(ds.getSpace().getSimpleExtentNpoints()));
  ds.read(v.data(), H5::PredType::NATIVE_INT64);
  return v;
}

std::string summary(const Counts& c) {
  return std::to_string(c.rhs_calls) + " RHS calls, " + std::to_string(c.accepted_steps) + " steps (" +
         std::to_string(c.rejected_steps) + " rejected)";
}

}  // namespace

TEST_CASE("simulate writes its work counters on /timeseries and prints them", "[cli][work][hdf5]") {
  for (const std::string stepper : {"dopri5", "rodas"}) {
    INFO(stepper);
    const std::string out = temp_path("work-simulate-" + stepper + ".h5");
    const auto r = run_tether("simulate --model.type=reduced --output.duration=6000 --integrator.stepper=" + stepper +
                              " --force -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    const Counts c = group_counts(out, "/timeseries");
    CHECK(c.rhs_calls > c.accepted_steps);
    CHECK(c.accepted_steps > 0);
    CHECK_THAT(r.output, Contains(summary(c)));
    if (stepper == "rodas") {
      CHECK(c.jacobian_evaluations == c.accepted_steps);
      CHECK(c.factorisations == c.accepted_steps + c.rejected_steps);
    } else {
      CHECK(c.jacobian_evaluations == 0);
      CHECK(c.factorisations == 0);
    }
  }
}

TEST_CASE("poincare and lyapunov write their work counters on each result group", "[cli][work][hdf5]") {
  const std::string section = temp_path("work-poincare.h5");
  const auto p = run_tether("poincare --model.type=reduced --orbit.eccentricity=0.1 --analysis.transient_orbits=2 "
                            "--analysis.samples=3 --force -o " + section);
  INFO(p.output);
  REQUIRE(p.status == 0);
  const Counts pc = group_counts(section, "/poincare");
  CHECK(pc.accepted_steps > 0);
  CHECK_THAT(p.output, Contains(summary(pc)));

  const std::string exponents = temp_path("work-lyapunov.h5");
  const auto l = run_tether("lyapunov --model.type=reduced --orbit.eccentricity=0.1 --analysis.transient_orbits=0 "
                            "--analysis.lyapunov_time=20000 --force -o " + exponents);
  INFO(l.output);
  REQUIRE(l.status == 0);
  const Counts spectrum = group_counts(exponents, "/lyapunov");
  const Counts pair = group_counts(exponents, "/lyapunov/two_trajectory");
  CHECK(spectrum.accepted_steps > 0);
  CHECK(pair.accepted_steps > 0);
  CHECK_THAT(l.output, Contains(summary(spectrum)));
  CHECK_THAT(l.output, Contains(summary(pair)));
}

TEST_CASE("bifurcation writes each point's work counters and their total", "[cli][work][hdf5][sweeps]") {
  const std::string out = temp_path("work-bifurcation.h5");
  const auto r = run_tether("bifurcation --model.type=reduced --analysis.from=0 --analysis.to=0.3 --analysis.count=4 "
                            "--analysis.transient_orbits=4 --analysis.samples=6 --threads 2 --force -o " + out);
  INFO(r.output);
  REQUIRE(r.status == 0);
  const std::vector<std::int64_t> rhs = count_dataset(out, "/bifurcation/rhs_calls");
  const std::vector<std::int64_t> accepted = count_dataset(out, "/bifurcation/accepted_steps");
  const std::vector<std::int64_t> rejected = count_dataset(out, "/bifurcation/rejected_steps");
  REQUIRE(rhs.size() == 4);
  for (std::size_t i = 0; i < rhs.size(); ++i) {
    CHECK(accepted[i] > 0);
    CHECK(rhs[i] == 1 + 6 * (accepted[i] + rejected[i]));  // Dormand-Prince: FSAL, 6 stages a trial
  }
  const Counts total = group_counts(out, "/bifurcation");
  CHECK(total.rhs_calls == std::accumulate(rhs.begin(), rhs.end(), std::int64_t{0}));
  CHECK(total.accepted_steps == std::accumulate(accepted.begin(), accepted.end(), std::int64_t{0}));
  CHECK_THAT(r.output, Contains(summary(total)));
}

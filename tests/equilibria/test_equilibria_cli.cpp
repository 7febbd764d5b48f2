// `tether equilibria` end to end: it runs, prints the report and writes the HDF5 layout.
#include <H5Cpp.h>
#include <catch2/catch.hpp>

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

}  // namespace

TEST_CASE("tether equilibria writes the four reduced equilibria to HDF5", "[equilibria][cli]") {
  const std::string out = temp_path("eq-reduced.h5");
  std::filesystem::remove(out);
  REQUIRE(run("equilibria --model.type=reduced -o " + out) == 0);
  H5::H5File f(out, H5F_ACC_RDONLY);
  const std::vector<double> pitch = read_doubles(f, "/equilibria/pitch");
  REQUIRE(pitch.size() == 4);
  CHECK(std::abs(pitch[0]) < 1e-9);                      // down
  CHECK(std::abs(pitch[1] - 3.14159265358979) < 1e-9);   // up
  CHECK(std::abs(pitch[2] - 1.57005) < 1e-5);            // along+
  CHECK(std::abs(pitch[3] + 1.57005) < 1e-5);            // along-
  for (const char* name : {"x", "y", "tension", "eigenvalues_real", "eigenvalues_imag", "periods", "type"})
    CHECK(f.nameExists(std::string("/equilibria/") + name));
  H5::DataSet ds = f.openDataSet("/equilibria/pitch");
  CHECK(read_string_attribute(ds, "units") == "rad");
  H5::DataSet re = f.openDataSet("/equilibria/eigenvalues_real");
  hsize_t dims[2];
  re.getSpace().getSimpleExtentDims(dims);
  CHECK(dims[0] == 4);
  CHECK(dims[1] == 4);
  // The dimension scales are attached (what xarray needs).
  CHECK(re.attrExists("DIMENSION_LIST"));
  // A second run refuses to overwrite without --force.
  CHECK(run("equilibria --model.type=reduced -o " + out) == 2);
  std::filesystem::remove(out);
}

TEST_CASE("tether equilibria: full model and a parameter sweep", "[equilibria][cli]") {
  const std::string out = temp_path("eq-full.h5");
  std::filesystem::remove(out);
  REQUIRE(run("equilibria --model.nodes=4 --sweep orbit.perigee_altitude=300e3:500e3:3 -o " + out) == 0);
  H5::H5File f(out, H5F_ACC_RDONLY);
  const std::vector<double> altitude = read_doubles(f, "/equilibria/orbit.perigee_altitude");
  REQUIRE(altitude.size() == 12);  // 3 sweep points × 4 equilibria
  CHECK(altitude.front() == 300e3);
  CHECK(altitude.back() == 500e3);
  H5::DataSet re = f.openDataSet("/equilibria/eigenvalues_real");
  hsize_t dims[2];
  re.getSpace().getSimpleExtentDims(dims);
  CHECK(dims[1] == 6 * (4 + 2));
  std::filesystem::remove(out);
  // Bad input: an elliptic orbit has no equilibria; the exit status is 2.
  CHECK(run("equilibria --orbit.eccentricity=0.1 -o " + out) == 2);
  CHECK(run("equilibria --sweep orbit.nonsense=1:2:3 -o " + out) == 2);
  CHECK_FALSE(std::filesystem::exists(out));
}

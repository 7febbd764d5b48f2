// The `tether` command line as a user meets it: exit statuses, error messages, output files.
#include <H5Cpp.h>
#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "../support/tether_command.hpp"
#include "tether/version.hpp"

namespace fs = std::filesystem;

namespace {

using Result = tether::testing::CommandResult;

Result run(const std::string& arguments) { return tether::testing::run_tether(arguments); }

fs::path scratch(const std::string& name) { return tether::testing::temp_path(name); }

}  // namespace

TEST_CASE("tether --version prints the version and the git commit", "[cli]") {
  const Result r = run("--version");
  INFO(r.output);
  CHECK(r.status == 0);
  CHECK(r.output == std::string("tether ") + tether::version + " (git commit " + tether::git_commit + ")\n");
  // A 12-digit abbreviated hash when built from a git checkout (this suite always is).
  const std::string commit = tether::git_commit;
  CHECK(commit.size() == 12);
  CHECK(commit.find_first_not_of("0123456789abcdef") == std::string::npos);
}

TEST_CASE("bad input exits 2, names key, value and range, and writes nothing", "[cli]") {
  struct Case {
    const char* arguments;
    const char* expected;  // a fragment the message must contain
  };
  const Case cases[] = {
      {"--orbit.eccentricity=1", "orbit.eccentricity = 1 is not allowed: expected a number in [0, 1)"},
      {"--orbit.eccentricity=1.5", "orbit.eccentricity = 1.5 is not allowed: expected a number in [0, 1)"},
      {"--model.nodes=0", "model.nodes = 0 is not allowed: expected an integer in [1, 1000]"},
      {"--satellites.sub_mass=-1", "satellites.sub_mass = -1 is not allowed: expected a number in (0, inf)"},
      {"--tether.length=nan", "tether.length = nan is not allowed"},
      {"--orbit.perigee_altitude=90e3", "orbit.perigee_altitude = 90e3 is not allowed: expected a number in [100000,"},
      {"--orbit.colour=blue", "unknown key or option '--orbit.colour'"},
      {"missing-case-file.ini", "case file missing-case-file.ini does not exist"},
  };
  for (const Case& c : cases) {
    const fs::path out = scratch("bad.h5");
    fs::remove(out);
    const Result r = run(std::string("simulate ") + c.arguments + " -o " + out.string());
    INFO(c.arguments << " -> " << r.output);
    CHECK(r.status == 2);
    CHECK(r.output.find(c.expected) != std::string::npos);
    CHECK_FALSE(fs::exists(out));
  }
}

TEST_CASE("an unknown key in a case file is named with the file", "[cli]") {
  const fs::path ini = scratch("typo.ini");
  std::ofstream(ini) << "[orbit]\neccentricty = 0.1\n";
  const Result r = run("simulate " + ini.string() + " -o " + scratch("typo.h5").string());
  INFO(r.output);
  CHECK(r.status == 2);
  CHECK(r.output.find("orbit.eccentricty") != std::string::npos);
  CHECK(r.output.find(ini.filename().string()) != std::string::npos);
}

TEST_CASE("an existing result is not overwritten without --force", "[cli]") {
  const fs::path out = scratch("keep.h5");
  std::ofstream(out) << "precious";
  const Result r = run("simulate --model.type=reduced --output.duration=100 -o " + out.string());
  CHECK(r.status == 2);
  CHECK(r.output.find("pass --force") != std::string::npos);
  std::ifstream in(out);
  std::string content;
  in >> content;
  CHECK(content == "precious");
  const Result forced = run("simulate --model.type=reduced --output.duration=100 --force -q -o " + out.string());
  CHECK(forced.status == 0);
  CHECK(fs::file_size(out) > 1000);
}

TEST_CASE("command-line keys override the case file", "[cli]") {
  const fs::path ini = scratch("override.ini");
  std::ofstream(ini) << "[model]\ntype = reduced\n[orbit]\neccentricity = 0.3\n[output]\nduration = 50\n";
  const fs::path out = scratch("override.h5");
  const Result r = run("simulate " + ini.string() + " --orbit.eccentricity=0.1 --force -q -o " + out.string());
  INFO(r.output);
  REQUIRE(r.status == 0);
  // The resolved value is recorded in /parameters.
  H5::H5File file(out.string(), H5F_ACC_RDONLY);
  double e = -1.0;
  file.openGroup("/parameters").openAttribute("orbit.eccentricity").read(H5::PredType::NATIVE_DOUBLE, &e);
  CHECK(e == 0.1);
  H5::DataSet time = file.openDataSet("/timeseries/time");
  hsize_t n = 0;
  time.getSpace().getSimpleExtentDims(&n);
  CHECK(n == 51);  // 0..50 s at the default 1 s interval
}

TEST_CASE("help lists every key with its unit and default", "[cli]") {
  const Result r = run("--help");
  CHECK(r.status == 0);
  for (const char* fragment : {"--orbit.eccentricity", "unit -, default 0", "--tether.youngs_modulus",
                               "unit Pa, default 50000000000", "--environment.heating", "simulate"})
    CHECK(r.output.find(fragment) != std::string::npos);
  CHECK(run("simulate --help").status == 0);
  CHECK(run("frobnicate").status == 2);
}

TEST_CASE("a key repeated on the command line is refused; in a case file the last one wins", "[cli]") {
  const Result r = run("simulate --model.type=reduced --output.duration=10 --output.duration=20 -o " +
                       scratch("repeat.h5").string());
  CHECK(r.status == 2);
  CHECK(r.output.find("'--output.duration' cannot be specified more than once") != std::string::npos);
  const fs::path ini = scratch("repeat.ini");
  std::ofstream(ini) << "[model]\ntype = reduced\n[output]\nduration = 10\nduration = 20\n";
  const fs::path out = scratch("repeat-file.h5");
  REQUIRE(run("simulate " + ini.string() + " --force -q -o " + out.string()).status == 0);
  H5::H5File file(out.string(), H5F_ACC_RDONLY);
  double duration = 0.0;
  file.openGroup("/parameters").openAttribute("output.duration").read(H5::PredType::NATIVE_DOUBLE, &duration);
  CHECK(duration == 20.0);
}

TEST_CASE("numbers in every option are parsed whole and checked, and nothing is written", "[cli]") {
  struct Case {
    const char* arguments;
    const char* expected;
  };
  const Case cases[] = {
      {"equilibria --model.type=reduced --sweep orbit.perigee_altitude=2e5x:3e5:2",
       "--sweep FROM = 2e5x is not allowed: expected a finite number"},
      {"equilibria --model.type=reduced --sweep orbit.perigee_altitude=2e5:3e5:2.5",
       "--sweep COUNT = 2.5 is not allowed: expected an integer in [1, 10000]"},
      {"equilibria --model.type=reduced --seeds 10abc", "--seeds = 10abc is not allowed: expected an integer in [4, 1000]"},
      {"bifurcation --model.type=reduced --threads 2.5", "--threads = 2.5 is not allowed: expected an integer in [1, 4096]"},
      {"bifurcation --model.type=reduced --shard 1/2x", "--shard 1/2x is not allowed"},
      {"simulate --satellites.sub_mass=1e400", "satellites.sub_mass = 1e400 is not allowed: expected a number in (0, inf)"},
      {"simulate --satellites.mother_mass=inf", "satellites.mother_mass = inf is not allowed"},
      {"lyapunov --analysis.lyapunov_time=inf", "analysis.lyapunov_time = inf is not allowed"},
      {"lyapunov --analysis.ensemble=0", "analysis.ensemble = 0 is not allowed: expected an integer in [1, 10000]"},
      {"lyapunov --analysis.ensemble=2.5", "analysis.ensemble = 2.5 is not allowed: expected an integer in [1, 10000]"},
      {"lyapunov --analysis.ensemble_radius=0",
       "analysis.ensemble_radius = 0 is not allowed: expected a number in (0, 1]"},
      {"lyapunov --analysis.ensemble_radius=nan", "analysis.ensemble_radius = nan is not allowed"},
      {"lyapunov --analysis.separation=-1e-6",
       "analysis.separation = -1e-6 is not allowed: expected a number in [0, inf)"},
      {"lyapunov --analysis.separation=inf", "analysis.separation = inf is not allowed"},
      {"lyapunov --model.type=reduced --analysis.ensemble=4 --threads 0",
       "--threads = 0 is not allowed: expected an integer in [1, 4096]"},
      {"bifurcation --analysis.parameter=analysis.from", "analysis.parameter = analysis.from is not allowed"},
      {"simulate --integrator.rtol=1e-16", "integrator.rtol = 1e-16 is not allowed: expected a number in [2.22"},
      {"simulate --output.duration=1 --output.interval=1e-300",
       "output.interval = 1e-300 is not allowed: output.duration = 1 makes 1e+300 output samples, expected at most "
       "100000000"},
      {"simulate --output.duration=1 --output.interval=1e-12", "expected at most 100000000"},
      {"simulate --integrator.max_step=1e-9", "integrator.max_step = 1e-09 is not allowed"},
      {"lyapunov --model.type=reduced --orbit.eccentricity=0.1 --analysis.lyapunov_time=6000 "
       "--analysis.renormalisation_interval=1e-300",
       "analysis.renormalisation_interval = 1e-300 s is not allowed: analysis.lyapunov_time = 6000 s makes 6e+303 "
       "renormalisation blocks, expected at most 10000000"},
      {"simulate --environment.drag=true --orbit.eccentricity=0.1",
       "orbit.eccentricity = 0.1 is not allowed with environment.drag = true: with orbit.perigee_altitude = 350000 m "
       "the apogee altitude is 1845111 m, expected at most 600000 m"},
      {"bifurcation --environment.drag=true --analysis.from=0 --analysis.to=0.1 --analysis.count=3",
       "orbit.eccentricity = 0.1 is not allowed with environment.drag = true"},
  };
  for (const Case& c : cases) {
    const fs::path out = scratch("numbers.h5");
    fs::remove(out);
    const Result r = run(std::string(c.arguments) + " -o " + out.string());
    INFO(c.arguments << " -> " << r.output);
    CHECK(r.status == 2);
    CHECK(r.output.find(c.expected) != std::string::npos);
    CHECK_FALSE(fs::exists(out));
  }
}

TEST_CASE("case files: a BOM, blanks inside brackets and booleans in any case are read, NUL bytes refused",
          "[cli]") {
  const fs::path ini = scratch("friendly.ini"), out = scratch("friendly.h5");
  std::ofstream(ini) << "\xEF\xBB\xBF[ model ]\ntype = reduced\n[  output ]\nduration = 10\nfull_state = TRUE\n"
                        "[environment]\nj2 = True\ndrag = yes\nsolar_pressure = 1\n";
  const Result r = run("simulate " + ini.string() + " --force -q -o " + out.string());
  INFO(r.output);
  REQUIRE(r.status == 0);
  H5::H5File file(out.string(), H5F_ACC_RDONLY);
  H5::Group parameters = file.openGroup("/parameters");
  for (const char* key : {"output.full_state", "environment.j2", "environment.drag", "environment.solar_pressure"})
    CHECK(tether::testing::read_string_attribute(parameters, key) == "true");
  CHECK(file.nameExists("/timeseries/state"));

  const fs::path nul = scratch("nul.ini"), nul_out = scratch("nul.h5");
  std::ofstream(nul, std::ios::binary) << std::string("[output]\nduration = 1\0 0\n", 24);
  fs::remove(nul_out);
  const Result refused = run("simulate " + nul.string() + " -o " + nul_out.string());
  CHECK(refused.status == 2);
  CHECK(refused.output.find("holds a NUL byte at offset 21") != std::string::npos);
  CHECK_FALSE(fs::exists(nul_out));
}

TEST_CASE("a case file that is a FIFO or a directory is refused without opening it", "[cli]") {
  const fs::path fifo = scratch("case.fifo"), out = scratch("fifo.h5");
  fs::remove(fifo);
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  for (const fs::path& what : {fifo, fs::temp_directory_path()}) {
    const Result r = run("simulate " + what.string() + " -o " + out.string());  // would block forever on open()
    INFO(r.output);
    CHECK(r.status == 2);
    CHECK(r.output.find("case file " + what.string() + " is not a regular file") != std::string::npos);
    CHECK_FALSE(fs::exists(out));
  }
  fs::remove(fifo);
}

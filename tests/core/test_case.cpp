// Case validation: every message names the key, the value and the allowed range.
#include <catch2/catch.hpp>

#include "tether/case.hpp"

using namespace tether;

TEST_CASE("bad values are rejected with the key, the value and the range", "[case]") {
  Case c;
  CHECK_THROWS_WITH(set_case_value(c, "orbit.eccentricity", "1"),
                    "orbit.eccentricity = 1 is not allowed: expected a number in [0, 1)");
  CHECK_THROWS_WITH(set_case_value(c, "model.nodes", "0"),
                    "model.nodes = 0 is not allowed: expected an integer in [1, 1000]");
  CHECK_THROWS_WITH(set_case_value(c, "model.nodes", "2.5"), Catch::Contains("model.nodes = 2.5"));
  CHECK_THROWS_WITH(set_case_value(c, "satellites.sub_mass", "-3"),
                    "satellites.sub_mass = -3 is not allowed: expected a number in (0, inf)");
  CHECK_THROWS_WITH(set_case_value(c, "tether.length", "nan"), Catch::Contains("tether.length = nan"));
  CHECK_THROWS_WITH(set_case_value(c, "orbit.perigee_altitude", "99e3"),
                    Catch::Contains("orbit.perigee_altitude = 99e3") && Catch::Contains("[100000,"));
  CHECK_THROWS_WITH(set_case_value(c, "environment.j2", "maybe"), Catch::Contains("true or false"));
  CHECK_THROWS_WITH(set_case_value(c, "model.type", "rigid"), Catch::Contains("one of full | reduced"));
  CHECK_THROWS_WITH(set_case_value(c, "orbit.nonsense", "1"), Catch::Contains("unknown key 'orbit.nonsense'"));
  CHECK_THROWS_AS(set_case_value(c, "orbit.eccentricity", "0.1x"), CaseError);
}

TEST_CASE("good values round-trip through the key table", "[case]") {
  Case c;
  set_case_value(c, "orbit.eccentricity", "0.3625");
  set_case_value(c, "model.type", "reduced");
  set_case_value(c, "environment.heating", "true");
  CHECK(c.orbit.eccentricity == 0.3625);
  CHECK(c.model.type == ModelType::reduced);
  CHECK(c.environment.heating);
  set_case_value(c, "model.nodes", "1e1");  // exponent notation for an integer key
  CHECK(c.model.nodes == 10);
  CHECK(find_key("orbit.eccentricity")->get(c) == "0.3625");
  CHECK_NOTHROW(validate(c));
}

TEST_CASE("inconsistent cases are rejected", "[case]") {
  Case c;
  c.output.interval = 2 * c.output.duration;
  CHECK_THROWS_WITH(validate(c), Catch::Contains("output.interval"));
  Case d;
  d.analysis.parameter = "model.type";
  CHECK_THROWS_WITH(validate(d), Catch::Contains("analysis.parameter = model.type"));
}

TEST_CASE("one number parser: whole text, finite, integers without fractions", "[case]") {
  double v = 0.0;
  CHECK(parse_real(" 2e5 ", v));
  CHECK(v == 2e5);
  for (const char* bad : {"2e5x", "10abc", "", " ", "1e400", "-1e400", "inf", "-inf", "nan", "1,5", "0x"})
    CHECK_FALSE(parse_real(bad, v));
  CHECK_FALSE(parse_real(std::string("1\0" "2", 3), v));
  long long n = 0;
  CHECK(parse_integer("1e3", n));
  CHECK(n == 1000);
  CHECK(parse_integer("-7", n));
  CHECK(n == -7);
  for (const char* bad : {"2.5", "1e20", "10abc", "inf"}) CHECK_FALSE(parse_integer(bad, n));
}

TEST_CASE("every real key refuses non-finite values, and booleans take any case", "[case]") {
  Case c;
  for (const KeySpec& k : case_keys()) {
    if (k.kind != KeySpec::Kind::real) continue;
    for (const char* bad : {"inf", "1e400", "-inf", "nan"}) {
      INFO(k.full_name() << " = " << bad);
      CHECK_THROWS_WITH(set_case_value(c, k.full_name(), bad),
                        Catch::Contains(k.full_name() + " = " + bad + " is not allowed"));
    }
  }
  CHECK_THROWS_WITH(set_case_value(c, "satellites.sub_mass", "1e400"),
                    "satellites.sub_mass = 1e400 is not allowed: expected a number in (0, inf)");
  for (const char* yes : {"TRUE", "True", "yes", "YES", "1", "on"}) {
    c.environment.j2 = false;
    set_case_value(c, "environment.j2", yes);
    CHECK(c.environment.j2);
  }
  for (const char* no : {"FALSE", "False", "no", "0", "off"}) {
    c.environment.j2 = true;
    set_case_value(c, "environment.j2", no);
    CHECK_FALSE(c.environment.j2);
  }
}

TEST_CASE("cross-key checks refuse runs that cannot finish sensibly, with the bound", "[case]") {
  Case c;
  CHECK_THROWS_WITH(set_case_value(c, "integrator.rtol", "1e-16"),
                    "integrator.rtol = 1e-16 is not allowed: expected a number in [2.220446049250313e-14, 0.01]");
  CHECK_THROWS_WITH(set_case_value(c, "integrator.tangent_tolerance", "0.5"),
                    "integrator.tangent_tolerance = 0.5 is not allowed: expected a number in [0, 0.01]");
  Case tangent;
  tangent.integrator.tangent_tolerance = 1e-300;  // a step that shrinks to nothing: refused, not run
  CHECK_THROWS_WITH(validate(tangent), "integrator.tangent_tolerance = 1e-300 is not allowed: expected 0 "
                                       "(integrator.atol and rtol) or a number in [2.220446049250313e-14, 0.01]");
  Case samples;
  samples.output.duration = 1;
  samples.output.interval = 1e-300;
  CHECK_THROWS_WITH(validate(samples), Catch::Contains("output.interval = 1e-300 is not allowed") &&
                                           Catch::Contains("expected at most 100000000"));
  Case steps;
  steps.integrator.max_step = 1e-9;
  CHECK_THROWS_WITH(validate(steps), Catch::Contains("integrator.max_step = 1e-09 is not allowed") &&
                                         Catch::Contains("expected at most integrator.max_steps = 100000000"));
  Case blocks;
  blocks.analysis.lyapunov_time = 6000;
  blocks.analysis.renormalisation_interval = 1e-300;
  CHECK_THROWS_WITH(validate(blocks), Catch::Contains("analysis.renormalisation_interval = 1e-300 s is not allowed") &&
                                          Catch::Contains("expected at most 10000000"));
  Case default_interval;  // 1/20 orbit: 200 orbits' worth of blocks is fine, 1e10 s is not
  default_interval.analysis.lyapunov_time = 1e10;
  CHECK_THROWS_WITH(validate(default_interval), Catch::Contains("renormalisation blocks, expected at most 10000000"));
  Case orbits;  // the time in orbits, at 20 blocks an orbit: 5e5 orbits make 1e7 blocks
  orbits.analysis.lyapunov_orbits = 499999;
  CHECK_NOTHROW(validate(orbits));
  orbits.analysis.lyapunov_orbits = 500001;
  CHECK_THROWS_WITH(validate(orbits), Catch::Contains("renormalisation blocks, expected at most 10000000"));
  const double period = 5480.0;
  CHECK(lyapunov_duration(orbits, period) == 500001 * period);
  CHECK(renormalisation_interval(orbits, period) == period / 20);
  orbits.analysis.lyapunov_time = 1e5;  // a time in seconds wins
  orbits.analysis.renormalisation_interval = 50;
  CHECK(lyapunov_duration(orbits, period) == 1e5);
  CHECK(renormalisation_interval(orbits, period) == 50);
  Case own_grid;
  own_grid.analysis.parameter = "analysis.from";
  CHECK_THROWS_WITH(validate(own_grid), Catch::Contains("analysis.parameter = analysis.from is not allowed"));
  // With drag, the apogee must stay within the density fit (at most 600 km): from a 350 km
  // perigee, e = 0.01 reaches 486 km, e = 0.02 reaches 625 km. Without drag, no such bound.
  Case drag;
  drag.environment.drag = true;
  drag.orbit.eccentricity = 0.01;
  CHECK_NOTHROW(validate(drag));
  drag.orbit.eccentricity = 0.02;
  CHECK_THROWS_WITH(validate(drag),
                    "orbit.eccentricity = 0.02 is not allowed with environment.drag = true: with "
                    "orbit.perigee_altitude = 350000 m the apogee altitude is 624612 m, expected at most 600000 m "
                    "(the top of the atmosphere model's fitted range, 200-600 km)");
  drag.environment.drag = false;
  CHECK_NOTHROW(validate(drag));
  CHECK_NOTHROW(validate(Case{}));
}

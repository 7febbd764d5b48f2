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
                    "satellites.sub_mass = -3 is not allowed: expected a number in (0, inf]");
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

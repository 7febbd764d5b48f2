// `tether map` end to end, on small reduced-model maps: the grid's coordinates and shape as
// xarray reads them; the map against its points run one by one (1 x 1 maps), bit for bit;
// the same bits for 1 or 2 threads, 2 merged shards, 2 MPI ranks, and a kill -9 then
// --resume; ⟨Y⟩ at most 2 on a regular libration and well above 2 at the paper's chaotic
// e = 0.3625 (Fig. 16); the refusals of bad axes; and scripts/paper/map_figure.py drawing a
// map. The oracles are second ways of running the same points (compare_h5.py) and MEGNO's
// limits (2 quasi-periodic, growing when chaotic).
#include <signal.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "../support/tether_command.hpp"

using Catch::Matchers::Contains;
using tether::testing::run_shell;
using tether::testing::run_tether;
using tether::testing::temp_path;

namespace {

namespace fs = std::filesystem;

// 3 x 2 points, 2 transient orbits, 4 orbits of indicators, renormalised every 1/10 orbit.
const std::string axes = " --map.x=orbit.eccentricity:0:0.2:3 --map.y=initial.pitch:0.01:0.02:2";
const std::string small = " --model.type=reduced --analysis.transient_orbits=2 --analysis.lyapunov_time=22000"
                          " --analysis.renormalisation_interval=550";

tether::testing::CommandResult map(const std::string& args) { return run_tether("map" + small + " " + args); }

bool identical(const std::string& a, const std::string& b) {
  const auto r = run_shell(std::string(TETHER_PYTHON) + " " + TETHER_COMPARE_SCRIPT + " " + a + " " + b + " map");
  INFO(r.output);
  return r.status == 0;
}

bool python(const std::string& code) {
  const auto r = run_shell(std::string(TETHER_PYTHON) + " -c \"" + code + "\"");
  INFO(code << "\n" << r.output);
  return r.status == 0;
}

}  // namespace

TEST_CASE("a map's coordinates, shape and units, opened by xarray", "[sweeps][map][hdf5]") {
  const std::string out = temp_path("map-grid.h5");
  const auto r = map(axes + " --force -o " + out);
  INFO(r.output);
  REQUIRE(r.status == 0);
  CHECK(python("import xarray, numpy as np; "
               "ds = xarray.open_dataset('" + out + "', group='map'); "
               "assert list(ds.orbit_eccentricity.values) == [0.0, 0.1, 0.2], ds.orbit_eccentricity.values; "
               "assert list(ds.initial_pitch.values) == [0.01, 0.02], ds.initial_pitch.values; "
               "names = ['megno', 'sali', 'lyapunov', 'tumbled', 'max_pitch', 'slack_fraction', 'status', 'message']; "
               "assert all(ds[n].dims == ('initial_pitch', 'orbit_eccentricity') for n in names); "
               "assert ds.megno.shape == (2, 3); "
               "assert ds.lyapunov.attrs['units'] == '1/s' and ds.max_pitch.attrs['units'] == 'rad'; "
               "assert ds.orbit_eccentricity.attrs['units'] == '-' and ds.initial_pitch.attrs['units'] == 'rad'; "
               "assert (ds.status.values == 0).all(), ds.message.values; "
               "assert np.isfinite(ds.megno.values).all() and np.isfinite(ds.sali.values).all(); "
               // max |θ| is read at the steps: it may miss a turning point of amplitude 0.01
               // by 0.01 ω² h²/8, 1e-4 of it for steps up to 14.6 s (ω = √3 n), a sixth of the
               // 89 s length oscillation's period, which no step at 1e-10 reaches (they
               // average 1.2 s here).
               "assert (ds.max_pitch.values >= 0.01 * (1 - 1e-4)).all(); "
               "assert ds.attrs['x'] == 'orbit.eccentricity' and ds.attrs['y'] == 'initial.pitch'"));
}

TEST_CASE("a map holds the same bits as its points run one by one", "[sweeps][map]") {
  const std::string whole = temp_path("map-whole.h5");
  REQUIRE(map(axes + " --force -o " + whole).status == 0);
  const char* e[] = {"0", "0.1", "0.2"};
  const char* pitch[] = {"0.01", "0.02"};
  std::string singles = "[";
  for (int iy = 0; iy < 2; ++iy)
    for (int ix = 0; ix < 3; ++ix) {
      const std::string one = temp_path("map-one-" + std::to_string(iy) + std::to_string(ix) + ".h5");
      REQUIRE(map(std::string(" --map.x=orbit.eccentricity:") + e[ix] + ":" + e[ix] + ":1 --map.y=initial.pitch:" +
                  pitch[iy] + ":" + pitch[iy] + ":1 --force -o " + one)
                  .status == 0);
      singles += "('" + one + "', " + std::to_string(iy) + ", " + std::to_string(ix) + "), ";
    }
  singles += "]";
  CHECK(python("import h5py; "
               "w = h5py.File('" + whole + "', 'r')['map']; "
               "names = ['megno', 'sali', 'lyapunov', 'tumbled', 'max_pitch', 'slack_fraction', 'status', 'rhs_calls']; "
               "bad = [(p, n) for p, iy, ix in " + singles + " for n in names "
               "if h5py.File(p, 'r')['map'][n][0, 0].tobytes() != w[n][iy, ix].tobytes()]; "
               "assert not bad, bad"));
}

TEST_CASE("a map has the same bits for 1 or 2 threads, 2 merged shards, 2 ranks and a resume", "[sweeps][map]") {
  const std::string serial = temp_path("map-serial.h5"), two = temp_path("map-two.h5"), s1 = temp_path("map-s1.h5"),
                    s2 = temp_path("map-s2.h5"), merged = temp_path("map-merged.h5"), killed = temp_path("map-killed.h5");
  REQUIRE(map(axes + " --threads 1 --force -o " + serial).status == 0);
  REQUIRE(map(axes + " --threads 2 --force -o " + two).status == 0);
  CHECK(identical(serial, two));
  REQUIRE(map(axes + " --shard 1/2 --force -o " + s1).status == 0);
  REQUIRE(map(axes + " --shard 2/2 --force -o " + s2).status == 0);
  const auto m = run_tether("merge --force " + merged + " " + s2 + " " + s1);
  INFO(m.output);
  REQUIRE(m.status == 0);
  CHECK(identical(serial, merged));

  fs::remove(killed);
  fs::remove(killed + ".checkpoint");
  // The test hook SIGKILLs the process right after its 2nd checkpoint record.
  const auto k = run_shell("TETHER_SWEEP_ABORT_AFTER=2 " + std::string(TETHER_EXECUTABLE) + " map" + small + axes +
                           " --threads 1 --force -o " + killed);
  CHECK(k.status == 128 + SIGKILL);
  CHECK_FALSE(fs::exists(killed));
  REQUIRE(fs::exists(killed + ".checkpoint"));
  const auto resumed = map(axes + " --threads 2 --resume -o " + killed);
  INFO(resumed.output);
  REQUIRE(resumed.status == 0);
  CHECK_THAT(resumed.output, Contains("resuming: 2 of 6 points already done"));
  CHECK(identical(serial, killed));
  // A checkpoint of another map is refused.
  fs::remove(killed);
  REQUIRE(run_shell("TETHER_SWEEP_ABORT_AFTER=1 " + std::string(TETHER_EXECUTABLE) + " map" + small + axes +
                    " --threads 1 --force -o " + killed).status == 128 + SIGKILL);
  const auto other = map(" --map.x=orbit.eccentricity:0:0.3:3 --map.y=initial.pitch:0.01:0.02:2 --resume -o " + killed);
  CHECK(other.status == 2);
  CHECK_THAT(other.output, Contains("belongs to a different case or grid"));

  if (std::string(TETHER_MPIRUN).empty()) {
    WARN("built without MPI (TETHER_WITH_MPI=OFF) or no mpirun: the 2-rank run is not checked");
    return;
  }
  const std::string ranks = temp_path("map-ranks.h5");
  const auto r = run_shell(std::string(TETHER_MPIRUN) + " --oversubscribe --allow-run-as-root -n 2 " +
                           TETHER_EXECUTABLE + " map" + small + axes + " --threads 1 --force -o " + ranks);
  INFO(r.output);
  REQUIRE(r.status == 0);
  CHECK(identical(serial, ranks));
}

// Fig. 14's line θ0 = π/150: the reduced model librates regularly at small e and is chaotic
// at e = 0.3625 (Fig. 16). ⟨Y⟩ → 0 near a stable periodic orbit, 2 on a torus; on chaos it
// grows as λ1 T/2 (here over 100 orbits).
TEST_CASE("MEGNO is at most 2 on a regular libration and well above 2 at e = 0.3625", "[sweeps][map]") {
  const std::string out = temp_path("map-megno.h5");
  const auto r = run_tether("map --model.type=reduced --analysis.transient_orbits=0 --analysis.lyapunov_time=549000"
                            " --integrator.rtol=1e-8 --integrator.atol=1e-8"
                            " --map.x=orbit.eccentricity:0.01:0.3625:2 --map.y=initial.pitch:0.020943951023931954:"
                            "0.020943951023931954:1 --force -o " + out);
  INFO(r.output);
  REQUIRE(r.status == 0);
  CHECK(python("import h5py, numpy as np; "
               "m = h5py.File('" + out + "', 'r')['map']; "
               "y = m['megno'][0]; t = m['tumbled'][0]; p = m['max_pitch'][0]; "
               "assert (m['status'][0] == 0).all(), m['message'][0]; "
               "assert y[0] < 2.5 and t[0] == 0 and p[0] < 0.1, (y, t, p); "
               "assert y[1] > 4, y"));
}

TEST_CASE("bad map axes are refused with exit 2, naming the key, value and range, and write no file",
          "[sweeps][map][cli]") {
  const std::string out = temp_path("map-refused.h5");
  const std::string y = " --map.y=initial.pitch:0:0.1:2";
  const struct {
    std::string args, expected;
  } cases[] = {
      {" --map.x=analysis.from:0:1:2" + y, "its key analysis.from is not a real-valued case key"},
      {" --map.x=model.type:0:1:2" + y, "its key model.type is not a real-valued case key"},
      {" --map.x=orbit.nothing:0:1:2" + y, "its key orbit.nothing is not"},
      {" --map.x=orbit.eccentricity:0:1.5:2" + y, "orbit.eccentricity = 1.5 is not allowed: expected"},
      {" --map.x=orbit.eccentricity:nan:0.3:2" + y, "--map.x FROM = nan is not allowed: expected a finite number"},
      {" --map.x=orbit.eccentricity:0:0.3:0" + y, "--map.x N = 0 is not allowed: expected an integer in [1, 10000000]"},
      {" --map.x=orbit.eccentricity:0:0.3:2.5" + y, "--map.x N = 2.5 is not allowed"},
      {" --map.x=orbit.eccentricity:0:0.3" + y, "--map.x = orbit.eccentricity:0:0.3 is not allowed: expected KEY:FROM:TO:N"},
      {" --map.x=initial.pitch:0:0.3:2" + y, "--map.x and --map.y are both initial.pitch"},
      {" --map.x=orbit.eccentricity:0:0.3:2", "--map.y=KEY:FROM:TO:N is required"},
      {" --map.x=orbit.eccentricity:0:0.3:2" + y + " --analysis.seeding=continuation",
       "analysis.seeding = continuation is not allowed for tether map: expected fixed"},
  };
  for (const auto& c : cases) {
    fs::remove(out);
    const auto r = run_tether("map --model.type=reduced" + c.args + " -o " + out);
    INFO(c.args << "\n" << r.output);
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Contains(c.expected));
    CHECK_FALSE(fs::exists(out));
  }
}

TEST_CASE("scripts/paper/map_figure.py draws a map file as a PNG", "[sweeps][map]") {
  const std::string out = temp_path("map-figure.h5"), png = temp_path("map-figure.png");
  REQUIRE(map(axes + " --force -o " + out).status == 0);
  fs::remove(png);
  const auto r = run_shell(std::string(TETHER_PYTHON) + " " + TETHER_SOURCE_DIR + "/scripts/paper/map_figure.py " + out +
                           " " + png);
  INFO(r.output);
  CHECK(r.status == 0);
  CHECK(tether::testing::slurp(png).substr(1, 3) == "PNG");
}

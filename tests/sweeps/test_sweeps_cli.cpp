// `tether bifurcation` and `tether merge` end to end, on a small reduced-model sweep:
// the same bits for 1 or 2 threads, 2 MPI ranks and 2 merged shards; kill -9 / SIGTERM
// then --resume gives the uninterrupted file; foreign or corrupt checkpoints are refused;
// xarray opens the result with the right coordinates; scripts/compare-diagrams gives the verdicts
// known for doctored copies of a diagram. The oracle for "same answer" is a second way of
// running the same sweep, compared byte by byte (compare_h5.py).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

using Catch::Matchers::Contains;

namespace {

namespace fs = std::filesystem;

// One scratch directory per test process, removed at exit.
struct ScratchDirectory {
  fs::path path = fs::temp_directory_path() / ("tether-sweeps-" + std::to_string(::getpid()));
  ScratchDirectory() { fs::create_directories(path); }
  ~ScratchDirectory() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string temp_path(const std::string& name) {
  static const ScratchDirectory dir;
  return (dir.path / name).string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Run {
  int status;          // exit status, or 128 + signal
  std::string output;  // stdout and stderr
};

Run shell(const std::string& command) {
  const std::string log = temp_path("last-run.log");
  const int s = std::system((command + " > " + log + " 2>&1").c_str());
  Run r{WIFEXITED(s) ? WEXITSTATUS(s) : 128 + WTERMSIG(s), slurp(log)};
  INFO(command << "\n" << r.output);
  return r;
}

const std::string exe = TETHER_EXECUTABLE;

// 6 points of e in [0, 0.3], 8 transient + 12 recorded perigee passages: ~0.1 s a run.
const std::string small = " --model.type=reduced --analysis.from=0 --analysis.to=0.3 --analysis.count=6"
                          " --analysis.transient_orbits=8 --analysis.samples=12";

Run bifurcation(const std::string& args) { return shell(exe + " bifurcation" + small + " " + args); }

bool identical(const std::string& a, const std::string& b) {
  const Run r = shell(std::string(TETHER_PYTHON) + " " + TETHER_COMPARE_SCRIPT + " " + a + " " + b);
  INFO(r.output);
  return r.status == 0;
}

void check_same_everywhere(const std::string& tag, const std::string& args) {
  const std::string serial = temp_path(tag + "-serial.h5"), two = temp_path(tag + "-threads.h5"),
                    s1 = temp_path(tag + "-s1.h5"), s2 = temp_path(tag + "-s2.h5"),
                    merged = temp_path(tag + "-merged.h5");
  REQUIRE(bifurcation(args + " --threads 1 --force -o " + serial).status == 0);
  REQUIRE(bifurcation(args + " --threads 2 --force -o " + two).status == 0);
  CHECK(identical(serial, two));
  REQUIRE(bifurcation(args + " --shard 1/2 --force -o " + s1).status == 0);
  REQUIRE(bifurcation(args + " --shard 2/2 --force -o " + s2).status == 0);
  REQUIRE(shell(exe + " merge --force " + merged + " " + s2 + " " + s1).status == 0);
  CHECK(identical(serial, merged));
  if (std::string(TETHER_MPIRUN).empty()) {
    WARN("built without MPI (TETHER_WITH_MPI=OFF) or no mpirun: the 2-rank run is not checked");
    return;
  }
  const std::string ranks = temp_path(tag + "-ranks.h5");
  const Run r = shell(std::string(TETHER_MPIRUN) + " --oversubscribe --allow-run-as-root -n 2 " + exe + " bifurcation" +
                      small + " " + args + " --threads 1 --force -o " + ranks);
  REQUIRE(r.status == 0);
  CHECK(identical(serial, ranks));
}

}  // namespace

TEST_CASE("fixed seeding: 1 or 2 threads, 2 merged shards and 2 MPI ranks give the same bits", "[sweeps][cli]") {
  check_same_everywhere("fixed", "");
}

TEST_CASE("fixed seeding with Lyapunov exponents, four points in lanes: the same bits every way", "[sweeps][cli]") {
  // The reduced model's points share lanes (orbit_diagram_task.hpp); each point's exponent
  // then runs from its lane's final state.
  check_same_everywhere("lanes", "--analysis.lyapunov=true --analysis.lyapunov_time=20000");
}

TEST_CASE("continuation chains with Lyapunov exponents: the same bits every way", "[sweeps][cli]") {
  check_same_everywhere("chains", "--analysis.seeding=continuation --analysis.continuation_block=2 "
                                  "--analysis.lyapunov=true --analysis.lyapunov_time=20000");
}

TEST_CASE("kill -9 partway then --resume gives the uninterrupted file", "[sweeps][cli][resume]") {
  const std::string reference = temp_path("ref.h5"), out = temp_path("killed.h5");
  REQUIRE(bifurcation("--threads 1 --force -o " + reference).status == 0);
  fs::remove(out);
  fs::remove(out + ".checkpoint");
  // The test hook SIGKILLs the process right after its 3rd checkpoint record.
  const Run k = shell("TETHER_SWEEP_ABORT_AFTER=3 " + exe + " bifurcation" + small + " --threads 2 --force -o " + out);
  CHECK(k.status == 128 + SIGKILL);
  CHECK_FALSE(fs::exists(out));
  REQUIRE(fs::exists(out + ".checkpoint"));
  // A second kill in the middle of writing a record: cut the last one short.
  const std::string bytes = slurp(out + ".checkpoint");
  std::ofstream(out + ".checkpoint", std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() - 20);

  const Run refused = bifurcation("--threads 2 -o " + out);
  CHECK(refused.status == 2);
  CHECK_THAT(refused.output, Contains("pass --resume"));
  const Run resumed = bifurcation("--threads 2 --resume -o " + out);
  REQUIRE(resumed.status == 0);
  CHECK_THAT(resumed.output, Contains("discarding an incomplete last record"));
  CHECK_THAT(resumed.output, Contains("resuming: 2 of 6 points already done"));
  CHECK(identical(reference, out));
  CHECK_FALSE(fs::exists(out + ".checkpoint"));  // removed once the file is committed
}

TEST_CASE("SIGTERM stops the sweep cleanly and --resume finishes it", "[sweeps][cli][resume]") {
  const std::string reference = temp_path("term-ref.h5"), out = temp_path("term.h5");
  const std::string args = " --model.type=reduced --analysis.from=0 --analysis.to=0.3 --analysis.count=6"
                           " --analysis.transient_orbits=20 --analysis.samples=40 --threads 1";
  REQUIRE(shell(exe + " bifurcation" + args + " --force -o " + reference).status == 0);
  fs::remove(out);
  fs::remove(out + ".checkpoint");
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const std::string command = "exec " + exe + " bifurcation" + args + " -o " + out + " > /dev/null 2>&1";
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait for the first finished point (header ~60 bytes, a record ~1 kB), then stop it.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline &&
         !(fs::exists(out + ".checkpoint") && fs::file_size(out + ".checkpoint") > 200))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (fs::exists(out)) {
    WARN("the sweep finished before SIGTERM arrived; nothing to resume");
    return;
  }
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 128 + SIGTERM);
  REQUIRE(shell(exe + " bifurcation" + args + " --resume -o " + out).status == 0);
  CHECK(identical(reference, out));
}

TEST_CASE("a checkpoint from a different case or a corrupt one is refused with a clear message",
          "[sweeps][cli][resume]") {
  const std::string out = temp_path("foreign.h5");
  fs::remove(out);
  shell("TETHER_SWEEP_ABORT_AFTER=2 " + exe + " bifurcation" + small + " --threads 1 --force -o " + out);
  REQUIRE(fs::exists(out + ".checkpoint"));
  const std::string good = slurp(out + ".checkpoint");

  const Run other = bifurcation("--tether.damping=0.06 --resume -o " + out);
  CHECK(other.status == 2);
  CHECK_THAT(other.output, Contains("belongs to a different case or grid"));
  const Run other_grid = shell(exe + " bifurcation --model.type=reduced --analysis.from=0 --analysis.to=0.3 "
                               "--analysis.count=7 --analysis.transient_orbits=8 --analysis.samples=12 --resume -o " + out);
  CHECK(other_grid.status == 2);
  CHECK_THAT(other_grid.output, Contains("belongs to a different case or grid"));

  std::string bad = good;
  bad[bad.size() - 100] ^= 0x01;  // inside the last record's payload
  std::ofstream(out + ".checkpoint", std::ios::binary | std::ios::trunc) << bad;
  const Run corrupt = bifurcation("--resume -o " + out);
  CHECK(corrupt.status == 2);
  CHECK_THAT(corrupt.output, Contains("is corrupt") && Contains("checksum"));
  CHECK_FALSE(fs::exists(out));
  fs::remove(out + ".checkpoint");
}

TEST_CASE("merge refuses shards of different sweeps and duplicate or missing shards", "[sweeps][cli][merge]") {
  const std::string a1 = temp_path("a1.h5"), a2 = temp_path("a2.h5"), b2 = temp_path("b2.h5"),
                    out = temp_path("bad-merge.h5");
  REQUIRE(bifurcation("--shard 1/2 --force -o " + a1).status == 0);
  REQUIRE(bifurcation("--shard 2/2 --force -o " + a2).status == 0);
  REQUIRE(bifurcation("--tether.damping=0.06 --shard 2/2 --force -o " + b2).status == 0);
  fs::remove(out);
  const Run mixed = shell(exe + " merge " + out + " " + a1 + " " + b2);
  CHECK(mixed.status == 2);
  CHECK_THAT(mixed.output, Contains("is from a different case or grid"));
  const Run gap = shell(exe + " merge " + out + " " + a1);
  CHECK(gap.status == 2);
  CHECK_THAT(gap.output, Contains("shard(s) 2/2 missing"));
  const Run twice = shell(exe + " merge " + out + " " + a1 + " " + a1 + " " + a2);
  CHECK(twice.status == 2);
  CHECK_THAT(twice.output, Contains("given twice"));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("merge takes -o OUT.h5 like every other command", "[sweeps][cli][merge]") {
  const std::string s1 = temp_path("o1.h5"), s2 = temp_path("o2.h5"), positional = temp_path("o-positional.h5"),
                    with_o = temp_path("o-option.h5"), with_equals = temp_path("o-equals.h5");
  REQUIRE(bifurcation("--shard 1/2 --force -o " + s1).status == 0);
  REQUIRE(bifurcation("--shard 2/2 --force -o " + s2).status == 0);
  REQUIRE(shell(exe + " merge --force " + positional + " " + s1 + " " + s2).status == 0);
  fs::remove(with_o);
  const Run r = shell(exe + " merge " + s1 + " -o " + with_o + " " + s2);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.output, Contains("-> " + with_o));
  CHECK(identical(positional, with_o));
  REQUIRE(shell(exe + " merge --force --output=" + with_equals + " " + s1 + " " + s2).status == 0);
  CHECK(identical(positional, with_equals));
  const Run twice = shell(exe + " merge -o " + with_o + " -o " + with_equals + " " + s1 + " " + s2);
  CHECK(twice.status == 2);
  CHECK_THAT(twice.output, Contains("the output is given twice"));
  const Run no_shard = shell(exe + " merge -o " + with_o);
  CHECK(no_shard.status == 2);
  CHECK_THAT(no_shard.output, Contains("at least one shard file"));
}

TEST_CASE("a build without MPI launched as several processes refuses, saying how to build with MPI",
          "[sweeps][cli]") {
  if (TETHER_BUILT_WITH_MPI) {
    WARN("built with MPI: the launcher's variables start MPI instead; checked in a TETHER_WITH_MPI=OFF build");
    return;
  }
  const std::string out = temp_path("no-mpi.h5");
  for (const std::string variable : {"OMPI_COMM_WORLD_SIZE=2", "PMI_SIZE=4"}) {
    fs::remove(out);
    const Run r = shell(variable + " " + exe + " bifurcation" + small + " -o " + out);
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Contains("but this tether was built without MPI") && Contains("-DTETHER_WITH_MPI=ON") &&
                             Contains(variable.substr(0, variable.find('='))));
    CHECK_FALSE(fs::exists(out));
    CHECK_FALSE(fs::exists(out + ".checkpoint"));
  }
  CHECK(shell("OMPI_COMM_WORLD_SIZE=1 " + exe + " bifurcation" + small + " -o " + out).status == 0);
}

TEST_CASE("a shard of a grid near the largest analysis.count starts at once", "[sweeps][cli]") {
  // 1e7 points, the last of 1e6 shards: 10 points. Memory and time before the first point
  // grow with the points computed, not with the grid; before, building the grid's 1e7 cases
  // and units took minutes and gigabytes. `timeout` is generous: the run takes about a second.
  const std::string out = temp_path("huge-grid.h5");
  const Run r = shell("timeout 120 " + exe + " bifurcation --model.type=reduced --analysis.to=0.3 "
                      "--analysis.count=10000000 --analysis.transient_orbits=1 --analysis.samples=2 "
                      "--shard 1000000/1000000 --force -o " + out);
  CHECK(r.status == 0);
  CHECK_THAT(r.output, Contains("10 points of orbit.eccentricity, shard 1000000/1000000 (10 ok, 0 failed)"));
  CHECK(fs::exists(out));
}

TEST_CASE("a failing grid point is recorded with its reason and the sweep goes on", "[sweeps][cli]") {
  // S hangs 10 km below M: with M's perigee at 110 km it starts below the 100 km floor.
  const std::string out = temp_path("reentry.h5");
  const Run r = shell(exe + " bifurcation --model.type=full --model.nodes=2 --environment.drag=true "
                      "--analysis.parameter=orbit.perigee_altitude --analysis.values=110e3,400e3 "
                      "--analysis.transient_orbits=1 --analysis.samples=2 --force -o " + out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.output, Contains("1 ok, 1 failed"));
  const std::string py = std::string(TETHER_PYTHON) +
                         " -c \"import h5py; f = h5py.File('" + out + "'); g = f['bifurcation'];"
                         " assert list(g['status'][()]) == [1, 0], g['status'][()];"
                         " m = g['message'][0]; m = m.decode() if isinstance(m, bytes) else m;"
                         " assert 're-entry' in m, m\"";
  CHECK(shell(py).status == 0);
}

TEST_CASE("xarray opens the result with the grid and sample coordinates", "[sweeps][cli][hdf5]") {
  const std::string out = temp_path("xarray.h5");
  REQUIRE(shell(exe + " bifurcation --model.type=reduced --analysis.values=0,0.05,0.2 --analysis.transient_orbits=2 "
                      "--analysis.samples=4 --analysis.lyapunov=true --analysis.lyapunov_time=20000 --force -o " + out)
              .status == 0);
  const std::string py =
      std::string(TETHER_PYTHON) + " -c \"import xarray, numpy as np; "
      "ds = xarray.open_dataset('" + out + "', engine='h5netcdf', group='bifurcation'); "
      "assert list(ds.orbit_eccentricity.values) == [0.0, 0.05, 0.2], ds.orbit_eccentricity.values; "
      "assert list(ds.sample.values) == [0, 1, 2, 3]; "
      "assert ds.pitch.dims == ('orbit_eccentricity', 'sample'), ds.pitch.dims; "
      "assert ds.pitch.attrs['units'] == 'rad' and ds.pitch_rate.attrs['units'] == 'rad/s'; "
      "assert ds.status.dims == ('orbit_eccentricity',) and list(ds.status.values) == [0, 0, 0]; "
      "assert ds.lyapunov.attrs['units'] == '1/s' and np.isfinite(ds.lyapunov.values).all(); "
      "assert np.isfinite(ds.pitch.values).all(); "
      "assert ds.attrs['parameter'] == 'orbit.eccentricity'\"";
  CHECK(shell(py).status == 0);
}

TEST_CASE("scripts/compare-diagrams judges regular points pointwise and the onset of tumbling, and refuses other grids",
          "[sweeps][cli][compare]") {
  // The reduced Fig. 14 case on two regular points and three tumbling ones (its first tumbling e
  // is 0.31-0.33 from θ0 = π/150); the second diagram at 1e-11 differs at the regular points by
  // about 1e-8 rad (measured 8.6e-9), far inside 1e-6 and far outside 1e-12. The other files are
  // copies of the first with one thing changed (h5py), so that the expected verdict is known.
  const std::string ini = std::string(TETHER_SOURCE_DIR) + "/sweeps/cases/fig14_bifurcation.ini";
  const std::string passages = " --analysis.transient_orbits=8 --analysis.samples=12 --force -o ";
  const std::string a = temp_path("diagram-case.h5"), tight = temp_path("diagram-tight.h5"),
                    reversed = temp_path("diagram-reversed.h5"), other = temp_path("diagram-other-grid.h5");
  REQUIRE(shell(exe + " bifurcation " + ini + " --analysis.values=0.1,0.2,0.33,0.36,0.39" + passages + a).status == 0);
  REQUIRE(shell(exe + " bifurcation " + ini + " --analysis.values=0.1,0.2,0.33,0.36,0.39 --integrator.rtol=1e-11 "
                      "--integrator.atol=1e-11" + passages + tight).status == 0);
  REQUIRE(shell(exe + " bifurcation " + ini + " --analysis.values=0.39,0.36,0.33,0.2,0.1" + passages + reversed).status == 0);
  REQUIRE(shell(exe + " bifurcation " + ini + " --analysis.values=0.1,0.2" + passages + other).status == 0);
  // copy(name, statement): a's copy with `statement` run on its /bifurcation group g.
  const auto copy = [&](const std::string& name, const std::string& statement) {
    const std::string out = temp_path(name);
    REQUIRE(shell(std::string(TETHER_PYTHON) + " -c \"import h5py, shutil; shutil.copy('" + a + "', '" + out +
                  "'); f = h5py.File('" + out + "', 'r+'); g = f['bifurcation']; " + statement + "\"")
                .status == 0);
    return out;
  };
  const std::string onset_next = copy("diagram-onset-next.h5", "g['pitch'][1, 0] = 3.0");  // e = 0.2 tumbles
  const std::string onset_far = copy("diagram-onset-far.h5", "g['pitch'][0, 0] = 3.0");    // e = 0.1 tumbles
  const std::string shifted = copy("diagram-shifted.h5", "g['pitch'][2:, :] += 10.0");     // disjoint: D = 1
  const std::string failed = copy("diagram-failed.h5", "g['status'][3] = 1");
  // judged(b, options, status, text): compare-diagrams a b options exits with status, saying text.
  const auto judged = [&](const std::string& b, const std::string& options, int status, const std::string& text) {
    const Run r = shell(std::string(TETHER_PYTHON) + " " + TETHER_SOURCE_DIR + "/scripts/compare-diagrams " + a + " " +
                        b + options);
    CHECK(r.status == status);
    CHECK_THAT(r.output, Contains(text));
  };

  judged(a, "", 0, "max |dtheta| = 0.00e+00 rad");
  judged(a, "", 0, "KS distance theta 0.000, theta rate 0.000");
  judged(tight, "", 0, "regular points (orbit.eccentricity < 0.31, 2 of 5)");
  judged(tight, " --tolerance 1e-12", 1, "DISAGREE");
  judged(reversed, "", 0, "agree");  // the same grid once sorted (lanes may round differently)
  // With no regular point the onset alone decides: one grid point apart passes, two do not.
  judged(onset_next, " --regular-below 0.05", 0, "first tumbling orbit.eccentricity: 0.33 against 0.2");
  judged(onset_far, " --regular-below 0.05", 1, "first tumbling orbit.eccentricity: 0.33 against 0.1");
  judged(shifted, "", 0, "KS distance theta 1.000, theta rate 0.000");
  judged(other, "", 2, "not the same grid (parameter orbit.eccentricity against orbit.eccentricity, 5 against 2 points");
  judged(failed, "", 2, "diagram-failed.h5: /bifurcation/status is not 0 (ok) at 1 points");
  judged(temp_path("no-such-diagram.h5"), "", 2, "no-such-diagram.h5: not a readable `tether bifurcation` file");
}

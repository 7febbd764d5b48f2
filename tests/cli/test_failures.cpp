// Failure behaviour of the `tether` command line (README "Failure behaviour"): a file that
// cannot be written, a full disk, signals, outputs that collide. Each case checks the exit
// status, the one-line message (with the OS's reason for a file error), that nothing appears
// under the final name and that no temporary is left.
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "../support/tether_command.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using tether::testing::files_starting_with;
using tether::testing::run_shell;
using tether::testing::run_tether;

namespace {

const std::string exe = TETHER_EXECUTABLE;

// A fresh, empty directory for one test.
std::string fresh_directory(const std::string& name) {
  const fs::path dir = tether::testing::temp_path(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

void check_nothing_left(const std::string& dir, const std::string& name) {
  CHECK_FALSE(fs::exists(dir + "/" + name));
  CHECK(files_starting_with(dir, name + ".tmp-").empty());
}

// The command run with a file-size limit and SIGXFSZ ignored, so that a write past `kib`
// KiB fails with EFBIG ("File too large"), as one on a full disk fails with ENOSPC: the same
// write() error path, without needing a small file system.
tether::testing::CommandResult run_with_file_limit(int kib, const std::string& arguments) {
  return run_shell("trap '' XFSZ; ulimit -f " + std::to_string(2 * kib) + "; exec " + exe + " " + arguments);
}

// Waits until `dir` holds a temporary of `name`: the run has opened its output.
bool wait_for_temporary(const std::string& dir, const std::string& name) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    if (!files_starting_with(dir, name + ".tmp-").empty()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// A full-model simulation that runs for seconds (~4 s here) and opens its output at the start.
const std::string long_simulation = "simulate --output.duration=4e5 --output.interval=100 -q";
// A reduced-model one that runs to its end in about 0.5 s here (some seconds under the
// sanitizers, where the full model's takes minutes), its output too opened at the start.
const std::string reduced_simulation = "simulate --model.type=reduced --output.duration=2e7 --output.interval=1000 -q";

}  // namespace

TEST_CASE("an output directory that cannot be written is refused up front with the OS's reason", "[cli][failure]") {
  const std::string dir = fresh_directory("read-only");
  ::chmod(dir.c_str(), 0555);
  const std::string shard = tether::testing::temp_path("some-shard.h5");
  std::ofstream(shard) << "x";
  ::chmod(shard.c_str(), 0644);
  for (const std::string& command :
       {std::string("simulate --model.type=reduced --output.duration=1"), std::string("atmosphere"), "merge " + shard}) {
    const auto r = run_shell(tether::testing::unprivileged() + exe + " " + command + " -o " + dir + "/x.h5");
    INFO(command << " -> " << r.output);
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Contains("error: output directory " + dir + " is not writable: Permission denied"));
    CHECK_THAT(r.output, !Contains("terminate called") && !Contains("HDF5-DIAG"));
    check_nothing_left(dir, "x.h5");
  }
}

TEST_CASE("a write that fails for lack of space exits 1 with the OS's reason and leaves no temporary",
          "[cli][failure]") {
  const std::string dir = fresh_directory("full");
  for (const std::string& command : std::initializer_list<std::string>{"simulate --model.type=reduced --output.duration=20000", "atmosphere"}) {
    const auto r = run_with_file_limit(2, command + " -o " + dir + "/full.h5");
    INFO(command << " -> " << r.output);
    CHECK(r.status == 1);
    CHECK_THAT(r.output, Contains("error: HDF5: ") && Contains("File too large"));
    CHECK_THAT(r.output, Contains(dir + "/full.h5 was not written"));
    CHECK_THAT(r.output, !Contains("terminate called") && !Contains("HDF5-DIAG"));
    check_nothing_left(dir, "full.h5");
  }
}

TEST_CASE("a checkpoint write that fails for lack of space is a failed run, not a signal", "[cli][failure]") {
  const std::string dir = fresh_directory("full-sweep");
  const auto r = run_with_file_limit(1, "bifurcation --model.type=reduced --analysis.count=4 "
                                        "--analysis.transient_orbits=2 --analysis.samples=100 --threads 1 -o " +
                                            dir + "/sweep.h5");
  INFO(r.output);
  CHECK(r.status == 1);
  CHECK_THAT(r.output, Contains("error: cannot write checkpoint") && Contains("File too large"));
  CHECK_THAT(r.output, Contains("--resume"));
  CHECK_THAT(r.output, !Contains("interrupted") && !Contains("signal"));
  check_nothing_left(dir, "sweep.h5");
}

TEST_CASE("SIGINT or SIGTERM during simulate removes the temporary", "[cli][failure]") {
  for (const int sig : {SIGINT, SIGTERM}) {
    const std::string dir = fresh_directory("signal");
    const pid_t pid = tether::testing::spawn_tether(long_simulation + " -o " + dir + "/sig.h5", dir + "/log");
    REQUIRE(wait_for_temporary(dir, "sig.h5"));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ::kill(pid, sig);
    CHECK(tether::testing::wait_status(pid) == 128 + sig);
    check_nothing_left(dir, "sig.h5");
  }
}

TEST_CASE("a temporary left by a process that is gone is removed by the next run", "[cli][failure]") {
  const std::string dir = fresh_directory("stale");
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  tether::testing::wait_status(dead);
  const std::string stale = dir + "/out.h5.tmp-" + std::to_string(dead);
  const std::string alive = dir + "/out.h5.tmp-" + std::to_string(::getpid());  // ours: running
  std::ofstream(stale) << "left by kill -9";
  std::ofstream(alive) << "still being written";
  const auto r = run_tether("simulate --model.type=reduced --output.duration=10 -q -o " + dir + "/out.h5");
  INFO(r.output);
  CHECK(r.status == 0);
  CHECK(fs::exists(dir + "/out.h5"));
  CHECK_FALSE(fs::exists(stale));
  CHECK(fs::exists(alive));
}

TEST_CASE("an output path that is a directory is refused before the run, even with --force", "[cli][failure]") {
  const std::string dir = fresh_directory("is-a-directory");
  fs::create_directories(dir + "/out.h5");
  for (const std::string& command : std::initializer_list<std::string>{"simulate --model.type=reduced", "atmosphere", "lyapunov --model.type=reduced"}) {
    const auto r = run_tether(command + " --force -o " + dir + "/out.h5");
    INFO(command << " -> " << r.output);
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Contains("error: output path " + dir + "/out.h5 is a directory"));
    CHECK(fs::is_empty(dir + "/out.h5"));
    CHECK(files_starting_with(dir, "out.h5.tmp-").empty());
  }
}

TEST_CASE("a file that appears under the output name during the run is not replaced without --force",
          "[cli][failure]") {
  const std::string dir = fresh_directory("appeared");
  const std::string out = dir + "/race.h5";
  const pid_t pid = tether::testing::spawn_tether(reduced_simulation + " -o " + out, dir + "/log");
  REQUIRE(wait_for_temporary(dir, "race.h5"));
  std::ofstream(out) << "written by someone else";
  const int status = tether::testing::wait_status(pid);
  const std::string log = tether::testing::slurp(dir + "/log");
  INFO(log);
  CHECK(status == 1);
  CHECK_THAT(log, Contains("error: output file " + out + " appeared during the run and was not replaced"));
  CHECK(tether::testing::slurp(out) == "written by someone else");
  CHECK(files_starting_with(dir, "race.h5.tmp-").empty());
}

TEST_CASE("a long simulate, poincare or lyapunov run reports its progress in simulated time", "[cli]") {
  // TETHER_PROGRESS_SECONDS=0.02 shortens the initial 10 s of silence; each run of the
  // reduced model takes about 0.1 s in the release build (some seconds under the sanitizers).
  struct Run {
    std::string arguments, prefix, end;
  };
  const std::string dir = fresh_directory("progress");
  for (const Run& run :
       {Run{"simulate --output.duration=4e6 --output.interval=1000", "tether simulate: ", "4e+06"},
        Run{"poincare --analysis.transient_orbits=0 --analysis.samples=1000", "tether poincare: ",
            "5.49212e+06"},  // 1000 orbits of 5492.1 s
        Run{"lyapunov --analysis.exponents=1 --analysis.transient_orbits=0 --analysis.lyapunov_time=2e5",
            "tether lyapunov (spectrum): ", "200000"}}) {
    const std::string command = " " + run.arguments + " --model.type=reduced -o " + dir + "/p.h5 --force";
    const auto r = run_shell("TETHER_PROGRESS_SECONDS=0.02 " + exe + command);
    INFO(command << " -> " << r.output);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output, Contains(run.prefix + "t = ") && Contains(" of " + run.end + " s (") && Contains("ETA"));
    const auto quiet = run_shell("TETHER_PROGRESS_SECONDS=0.02 " + exe + command + " -q");
    CHECK(quiet.output.find("t = ") == std::string::npos);
  }
}

TEST_CASE("a simulate run that exhausts its step budget fails with status 1 and keeps its samples", "[cli][failure]") {
  const std::string dir = fresh_directory("budget");
  const auto r = run_tether("simulate --model.type=reduced --integrator.max_steps=50 --output.duration=10000 -q -o " +
                            dir + "/b.h5");
  INFO(r.output);
  CHECK(r.status == 1);
  CHECK_THAT(r.output, Contains("step budget exhausted: 50 steps taken (integrator.max_steps)"));
  REQUIRE(fs::exists(dir + "/b.h5"));
  H5::H5File file(dir + "/b.h5", H5F_ACC_RDONLY);
  H5::Group root = file.openGroup("/");
  CHECK_THAT(tether::testing::read_string_attribute(root, "status"), Contains("failed: ") && Contains("step budget"));
  CHECK(files_starting_with(dir, "b.h5.tmp-").empty());
}

TEST_CASE("a stepper a command cannot honour is refused with exit 2, and nothing is written", "[cli][failure]") {
  // poincare, lyapunov and bifurcation locate their events on the dense output, which rkf78
  // lacks: each refuses it (for both models) instead of running Dormand-Prince in its place.
  const std::string dir = fresh_directory("stepper");
  for (const std::string command : {"poincare", "lyapunov", "bifurcation"}) {
    for (const std::string model : {"full", "reduced"}) {
      const auto r = run_tether(command + " --model.type=" + model + " --integrator.stepper=rkf78 -q -o " + dir +
                                "/s.h5");
      INFO(command << ", " << model << " model: " << r.output);
      CHECK(r.status == 2);
      CHECK_THAT(r.output, Contains("tether " + command + ": error: integrator.stepper = rkf78 is not allowed for tether " +
                                    command + ": expected one of dopri5 | dop853"));
      CHECK(r.output.find('\n') == r.output.size() - 1);  // one line
      CHECK(fs::is_empty(dir));  // no result, temporary or checkpoint
    }
  }
  // rodas needs the integrated system's Jacobian: lyapunov's tangent flow has none.
  for (const std::string model : {"full", "reduced"}) {
    const auto r = run_tether("lyapunov --model.type=" + model + " --integrator.stepper=rodas -q -o " + dir + "/s.h5");
    INFO(model << " model: " << r.output);
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Contains("integrator.stepper = rodas is not allowed for tether lyapunov: expected one of "
                                  "dopri5 | dop853 | lsrk134 (rodas needs the Jacobian of the system integrated"));
    CHECK(fs::is_empty(dir));
  }
  // The commands that step onto their output times, simulate and bench, honour rkf78; every
  // command honours dop853, and the event-located ones but lyapunov rodas (here short
  // reduced-model sections).
  const auto simulated = run_tether("simulate --model.type=reduced --integrator.stepper=rkf78 --output.duration=100 -q -o " +
                                    dir + "/r.h5");
  INFO(simulated.output);
  CHECK(simulated.status == 0);
  const auto section = run_tether("poincare --model.type=reduced --integrator.stepper=dop853 --analysis.transient_orbits=0 "
                                  "--analysis.samples=2 -q -o " + dir + "/d.h5");
  INFO(section.output);
  CHECK(section.status == 0);
  const auto stiff = run_tether("poincare --model.type=reduced --integrator.stepper=rodas --analysis.transient_orbits=0 "
                                "--analysis.samples=2 -q -o " + dir + "/rodas.h5");
  INFO(stiff.output);
  CHECK(stiff.status == 0);
}

#pragma once
// Helpers for tests that run the real `tether` executable, whose path tether_test_suite
// passes as TETHER_EXECUTABLE, and read back what it wrote.
#include <H5Cpp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace tether::testing {

// A fresh path in the temporary directory, unique to this test process.
inline std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("tether-test-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

struct CommandResult {
  int status;          // exit status, or -1 when killed by a signal
  std::string output;  // stdout and stderr together
};

// Runs a /bin/sh command line; `tether` in it must be spelled as TETHER_EXECUTABLE.
inline CommandResult run_shell(const std::string& command_line) {
  const std::string command = "(" + command_line + ") 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  const int raw = pclose(pipe);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, out};
}

inline CommandResult run_tether(const std::string& arguments) {
  return run_shell(std::string(TETHER_EXECUTABLE) + " " + arguments);
}

// Starts `tether arguments` in the background, its output into `log`; returns its pid.
inline pid_t spawn_tether(const std::string& arguments, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string command = "exec " + std::string(TETHER_EXECUTABLE) + " " + arguments + " > " + log + " 2>&1";
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

// The exit status of a spawned process, or 128 + the signal that killed it.
inline int wait_status(pid_t pid) {
  int raw = 0;
  ::waitpid(pid, &raw, 0);
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Files in `dir` whose name starts with `prefix`, e.g. the temporaries "out.h5.tmp-".
inline std::vector<std::string> files_starting_with(const std::string& dir, const std::string& prefix) {
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().filename().string().rfind(prefix, 0) == 0) found.push_back(e.path().string());
  return found;
}

// A prefix that runs a command as an unprivileged user when the tests run as root, for whom
// every directory is writable.
inline std::string unprivileged() {
  return ::geteuid() == 0 ? "setpriv --reuid=65534 --regid=65534 --clear-groups " : "";
}

inline std::vector<double> read_doubles(H5::H5File& f, const std::string& path) {
  H5::DataSet ds = f.openDataSet(path);
  std::vector<double> v(static_cast<std::size_t>(ds.getSpace().getSimpleExtentNpoints()));
  ds.read(v.data(), H5::PredType::NATIVE_DOUBLE);
  return v;
}

inline std::string read_string_attribute(H5::H5Object& object, const std::string& name) {
  H5::Attribute a = object.openAttribute(name);
  std::string s;
  a.read(a.getStrType(), s);
  return s;
}

}  // namespace tether::testing

#pragma once
// Helpers for tests that run the real `tether` executable, whose path tether_test_suite
// passes as TETHER_EXECUTABLE, and read back what it wrote.
#include <H5Cpp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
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

inline CommandResult run_tether(const std::string& arguments) {
  const std::string command = std::string(TETHER_EXECUTABLE) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  const int raw = pclose(pipe);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, out};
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

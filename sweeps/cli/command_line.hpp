#pragma once
// Command-line and case-file parsing for every `tether` subcommand.
//
//   tether <command> [CASE.ini] [--section.key=value ...] [-o FILE.h5] [--force] [--quiet]
//
// The INI case file has sections [model] [orbit] [initial] [tether] [satellites]
// [environment] [integrator] [output] [analysis]; command-line keys override it. Every
// key, its unit and default come from tether::case_keys(). Bad input throws UsageError
// or CaseError, whose message names the key, the value and the allowed range.
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include "options.hpp"
#include "tether/case.hpp"

namespace tether::cli {

struct CommandLine {
  std::string command;
  std::string case_file;  // empty: all defaults (the paper's ideal case)
  std::string output;     // HDF5 result path
  bool force = false;     // overwrite an existing output
  bool quiet = false;     // no progress output
  bool help = false;
  std::vector<std::string> extra;  // command-specific flags, e.g. --shard 1/4
  Case config;
  std::string text;  // the whole command line, for provenance
};

// Command-specific flags (beyond the case keys) that a command accepts, e.g. "shard".
struct ExtraFlag {
  std::string name;
  std::string meaning;
  bool takes_value;
};

CommandLine parse(int argc, const char* const* argv, const std::vector<ExtraFlag>& extra_flags = {});
void print_keys(std::ostream& out, const Case& defaults);
// The value of an extra flag, or `fallback` when absent ("" for a bare flag present).
std::string extra_value(const CommandLine& cl, const std::string& name, const std::string& fallback);
bool has_extra(const CommandLine& cl, const std::string& name);

// The text of a case file, refused (UsageError) when it is not a regular file (a FIFO, a
// directory: checked before it is read, so that nothing blocks) or holds a NUL byte; a UTF-8
// byte-order mark is dropped and "[ orbit ]" is read as "[orbit]".
std::string read_case_file(const std::string& path);

}  // namespace tether::cli

// libFuzzer harness over the case-file and command-line parsing (issue 16, item 5).
//
// An input is a case file, optionally preceded by one command line: if the input starts with
// "tether ", its first line is split at blanks into argv and the rest is the case file;
// otherwise the whole input is the case file of `tether simulate CASE`. So the shipped cases
// (sweeps/cases/*.ini) are seeds as they are, and fuzz/seeds/ adds command lines.
//
// The property: parsing either succeeds or refuses with the documented errors (UsageError,
// CaseError, both std::invalid_argument); any other exception, a crash, a hang or a sanitizer
// report is a finding. The commands' own options are parsed too: --shard, --threads, --seeds
// and --resume as bifurcation and equilibria do.
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/command_line.hpp"
#include "sweep/grid.hpp"

namespace {

// The case file each input is written to, one per process; removed after each input (libFuzzer
// does not run atexit handlers when it stops), so that no run leaves it behind.
const std::string& case_path() {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir && *dir ? dir : "/tmp") + "/tether-fuzz-" + std::to_string(::getpid()) + ".ini";
  }();
  return path;
}
struct RemovedAtEnd {
  ~RemovedAtEnd() { std::remove(case_path().c_str()); }
};

std::vector<std::string> split_blanks(const std::string& line) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t begin = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > begin) words.push_back(line.substr(begin, i - begin));
  }
  return words;
}

const std::vector<tether::cli::ExtraFlag> flags = {
    {"resume", "", false}, {"shard", "", true}, {"threads", "", true}, {"seeds", "", true}};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> words;
  std::string case_text = input;
  if (input.rfind("tether ", 0) == 0) {
    const std::size_t eol = std::min(input.find('\n'), input.size());
    words = split_blanks(input.substr(0, eol));
    case_text = eol < input.size() ? input.substr(eol + 1) : std::string();
  } else {
    words = {"tether", "simulate"};
  }
  const RemovedAtEnd remove_case_file;
  {
    std::ofstream out(case_path(), std::ios::binary | std::ios::trunc);
    out << case_text;
  }
  // The case file goes where a user puts it, right after the command (if the line has one).
  words.insert(words.begin() + std::min<std::size_t>(words.size(), 2), case_path());
  std::vector<const char*> argv;
  for (const std::string& w : words) argv.push_back(w.c_str());
  try {
    const tether::cli::CommandLine cl =
        tether::cli::parse(static_cast<int>(argv.size()), argv.data(), flags);
    if (tether::cli::has_extra(cl, "shard")) (void)tether::sweep::parse_shard(tether::cli::extra_value(cl, "shard", ""));
    if (tether::cli::has_extra(cl, "threads"))
      (void)tether::cli::integer_option("--threads", tether::cli::extra_value(cl, "threads", ""), 1, 4096);
    if (tether::cli::has_extra(cl, "seeds"))
      (void)tether::cli::integer_option("--seeds", tether::cli::extra_value(cl, "seeds", ""), 4, 1000);
  } catch (const std::invalid_argument&) {
    // UsageError, CaseError and parse_shard's refusal: a documented refusal, exit 2.
  }
  return 0;
}

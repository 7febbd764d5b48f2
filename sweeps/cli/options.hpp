#pragma once
// Refusals of the command line, and the numbers of command options (--sweep, --seeds, --shard,
// --threads, --map.x/y), shared by the subcommands and the sweep library (tether::sweep), which
// parses --map.x/y itself. Built into tether::sweep, so that the installed library is whole.
#include <stdexcept>
#include <string>

namespace tether::cli {

class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A command option's number, through the case keys' parser (tether::parse_integer): the whole
// text, an integer in [min, max]; otherwise UsageError "<what> = <text> is not allowed:
// expected an integer in [min, max]".
long long integer_option(const std::string& what, const std::string& text, long long min, long long max);
// A real number (tether::parse_real), finite; otherwise UsageError naming `what`.
double real_option(const std::string& what, const std::string& text);

}  // namespace tether::cli

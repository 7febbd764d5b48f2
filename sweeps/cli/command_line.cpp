#include "command_line.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <boost/program_options.hpp>
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iomanip>
#include <ostream>
#include <sstream>

namespace tether::cli {

namespace po = boost::program_options;

namespace {

po::options_description case_options() {
  po::options_description desc("case keys");
  for (const KeySpec& k : case_keys()) desc.add_options()(k.full_name().c_str(), po::value<std::string>(), "");
  return desc;
}

// Applies one source's keys in order, so that within a source the last value wins; keys in
// `overridden` (set by the command line, which beats the case file) are skipped. Returns the
// keys this source set.
std::vector<std::string> apply(const po::parsed_options& parsed, Case& c, const std::vector<std::string>& overridden,
                               const std::string& where) {
  std::vector<std::string> set;
  for (const po::option& o : parsed.options) {
    if (o.unregistered || o.value.empty()) continue;
    if (!find_key(o.string_key)) continue;  // a command flag, handled by the caller
    if (o.value.size() != 1) throw UsageError(o.string_key + " needs exactly one value" + where);
    if (std::find(overridden.begin(), overridden.end(), o.string_key) != overridden.end()) continue;
    try {
      set_case_value(c, o.string_key, o.value.front());
    } catch (const CaseError& e) {
      throw CaseError(std::string(e.what()) + where);
    }
    set.push_back(o.string_key);
  }
  return set;
}

}  // namespace

CommandLine parse(int argc, const char* const* argv, const std::vector<ExtraFlag>& extra_flags) {
  CommandLine cl;
  for (int i = 0; i < argc; ++i) cl.text += (i ? " " : "") + std::string(argv[i]);
  if (argc < 2) throw UsageError("no command given (try: tether --help)");
  cl.command = argv[1];
  cl.output = cl.command + ".h5";

  po::options_description general("general");
  general.add_options()("output,o", po::value<std::string>(), "")("force", "")("quiet,q", "")("help,h", "");
  for (const ExtraFlag& f : extra_flags) {
    if (f.takes_value) general.add_options()(f.name.c_str(), po::value<std::string>(), "");
    else general.add_options()(f.name.c_str(), "");
  }
  po::options_description all;
  all.add(general).add(case_options());
  po::positional_options_description positional;
  positional.add("case-file", 1);
  po::options_description hidden;
  hidden.add_options()("case-file", po::value<std::string>(), "");
  po::options_description with_hidden;
  with_hidden.add(all).add(hidden);

  po::parsed_options parsed(nullptr);
  try {
    parsed = po::command_line_parser(argc - 1, argv + 1).options(with_hidden).positional(positional).run();
  } catch (const po::unknown_option& e) {
    const std::string name = e.get_option_name();
    throw CaseError("unknown key or option '" + name.substr(0, name.find('=')) + "' (tether --help lists every key)");
  } catch (const po::error& e) {
    throw UsageError(e.what());
  }
  po::variables_map vm;
  try {
    po::store(parsed, vm);
  } catch (const po::error& e) {  // e.g. a key given twice on the command line
    throw UsageError(e.what());
  }
  cl.help = vm.count("help") > 0;
  cl.force = vm.count("force") > 0;
  cl.quiet = vm.count("quiet") > 0;
  if (vm.count("output")) cl.output = vm["output"].as<std::string>();
  for (const ExtraFlag& f : extra_flags) {
    if (!vm.count(f.name)) continue;
    cl.extra.push_back(f.name);
    cl.extra.push_back(f.takes_value ? vm[f.name].as<std::string>() : "");
  }
  if (cl.help) return cl;

  const std::vector<std::string> from_command_line = apply(parsed, cl.config, {}, " (command line)");
  if (vm.count("case-file")) {
    cl.case_file = vm["case-file"].as<std::string>();
    std::istringstream in(read_case_file(cl.case_file));
    try {
      apply(po::parse_config_file(in, case_options(), false), cl.config, from_command_line,
            " (in " + cl.case_file + ")");
    } catch (const po::unknown_option& e) {
      throw CaseError("unknown key '" + e.get_option_name() + "' in " + cl.case_file +
                      " (tether --help lists every key)");
    } catch (const po::error& e) {
      throw UsageError(std::string(e.what()) + " in " + cl.case_file);
    }
  }
  validate(cl.config);
  return cl;
}

void print_keys(std::ostream& out, const Case& defaults) {
  std::string section;
  for (const KeySpec& k : case_keys()) {
    if (k.section != section) {
      section = k.section;
      out << "\n[" << section << "]\n";
    }
    out << "  --" << std::left << std::setw(34) << k.full_name() << " " << k.meaning << "\n"
        << "     " << std::setw(34) << "" << "unit " << k.unit << ", default " << k.get(defaults) << ", "
        << k.range_text() << "\n";
  }
}

std::string read_case_file(const std::string& path) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then tells what it is.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw UsageError("case file " + path + " does not exist or cannot be read: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw UsageError("case file " + path + " is not a regular file (a FIFO, a directory or a device)");
  }
  std::string text;
  char buf[65536];
  ssize_t n = 0;
  while ((n = ::read(fd, buf, sizeof buf)) > 0 || (n < 0 && errno == EINTR))
    if (n > 0) text.append(buf, static_cast<std::size_t>(n));
  const int read_errno = errno;
  ::close(fd);
  if (n < 0) throw UsageError("case file " + path + " cannot be read: " + std::strerror(read_errno));
  const std::size_t nul = text.find('\0');
  if (nul != std::string::npos)
    throw UsageError("case file " + path + " holds a NUL byte at offset " + std::to_string(nul) +
                     "; a case file is text");
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);  // UTF-8 byte-order mark
  // "[ orbit ]" -> "[orbit]": blanks inside a section header are not part of its name.
  std::istringstream lines(text);
  std::string out, line;
  while (std::getline(lines, line)) {
    const std::size_t open = line.find_first_not_of(" \t"), close = line.find_last_not_of(" \t\r");
    if (open != std::string::npos && line[open] == '[' && line[close] == ']' && close > open) {
      const std::string inner = line.substr(open + 1, close - open - 1);
      const std::size_t a = inner.find_first_not_of(" \t"), b = inner.find_last_not_of(" \t");
      line = "[" + (a == std::string::npos ? std::string() : inner.substr(a, b - a + 1)) + "]";
    }
    out += line + "\n";
  }
  return out;
}

std::string extra_value(const CommandLine& cl, const std::string& name, const std::string& fallback) {
  for (std::size_t i = 0; i + 1 < cl.extra.size(); i += 2)
    if (cl.extra[i] == name) return cl.extra[i + 1];
  return fallback;
}

bool has_extra(const CommandLine& cl, const std::string& name) {
  for (std::size_t i = 0; i < cl.extra.size(); i += 2)
    if (cl.extra[i] == name) return true;
  return false;
}

}  // namespace tether::cli

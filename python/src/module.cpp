// _tether: the compiled half of the Python module `tether` (python/tether/__init__.py).
//
// It adds no computation of its own. A case is what the command line would carry: an
// optional case file and `--section.key=value` overrides, resolved by the command line's own
// parser (cli::parse: the key table, its ranges and the cross-key validation, with the same
// messages). A command is the command line's own subcommand (tether_commands), run in this
// process with those arguments and `-o OUTPUT --quiet`, so that it writes the very file the
// command line writes; the Python side reads it back into NumPy arrays.
//
// While a command runs the GIL is released. On the main thread SIGINT and SIGTERM are taken
// by interrupt.hpp's StopOnSignal, the sweep driver's graceful stop: a sweep, `poincare` and
// `lyapunov` stop within a step and `simulate` after the next output sample, none writing a
// result; then the interpreter's own handlers are put back, the signal is handed to them and
// PyErr_CheckSignals raises its exception (KeyboardInterrupt for Ctrl-C).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <csignal>
#include <exception>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cli/command_line.hpp"
#include "commands/commands.hpp"
#include "sweep/interrupt.hpp"
#include "tether/analysis/periods.hpp"
#include "tether/analysis/result_file.hpp"
#include "tether/case.hpp"
#include "tether/version.hpp"

namespace py = pybind11;

namespace {

using Overrides = std::vector<std::pair<std::string, std::string>>;

// The case's words of a command line: [CASE.ini] --section.key=value ... Only case keys: a
// name such as "output" or "force" would otherwise reach the parser as one of its flags.
std::vector<std::string> case_words(const std::string& file, const Overrides& overrides) {
  std::vector<std::string> words;
  if (!file.empty()) words.push_back(file);
  for (const auto& [key, value] : overrides) {
    if (!tether::find_key(key))
      throw tether::CaseError("unknown key or option '--" + key + "' (tether --help lists every key)");
    words.push_back("--" + key + "=" + value);
  }
  return words;
}

std::vector<const char*> pointers(const std::vector<std::string>& words) {
  std::vector<const char*> argv;
  for (const std::string& w : words) argv.push_back(w.c_str());
  argv.push_back(nullptr);
  return argv;
}

// Every key's value as a case file writes it (KeySpec::get), after the command line's parser
// and validation; a bad case raises ValueError with the command line's message.
std::map<std::string, std::string> resolve(const std::string& file, const Overrides& overrides) {
  std::vector<std::string> words = {"tether", "case"};
  for (std::string& w : case_words(file, overrides)) words.push_back(std::move(w));
  const std::vector<const char*> argv = pointers(words);
  tether::Case config;
  try {
    config = tether::cli::parse(static_cast<int>(words.size()), argv.data()).config;
  } catch (const std::invalid_argument& e) {  // CaseError, UsageError
    throw py::value_error(e.what());
  }
  std::map<std::string, std::string> values;
  for (const tether::KeySpec& k : tether::case_keys()) values[k.full_name()] = k.get(config);
  return values;
}

// (name, kind, unit, meaning, allowed range, default) of every key, in the table's order.
py::list keys() {
  const char* kinds[] = {"real", "integer", "boolean", "choice", "list"};
  const tether::Case defaults;
  py::list out;
  for (const tether::KeySpec& k : tether::case_keys())
    out.append(py::make_tuple(k.full_name(), kinds[static_cast<int>(k.kind)], k.unit, k.meaning, k.range_text(),
                              k.get(defaults)));
  return out;
}

using Command = int (*)(int, const char* const*);

Command find_command(const std::string& name) {
  namespace c = tether::commands;
  static const std::map<std::string, Command> commands = {
      {"simulate", c::simulate}, {"equilibria", c::equilibria}, {"poincare", c::poincare}, {"lyapunov", c::lyapunov}};
  const auto it = commands.find(name);
  if (it == commands.end()) throw py::value_error("unknown command '" + name + "'");
  return it->second;
}

bool on_main_thread() {
  const py::module_ threading = py::module_::import("threading");
  return threading.attr("current_thread")().is(threading.attr("main_thread")());
}

// Runs `tether COMMAND [CASE.ini] --key=value ... -o OUTPUT --quiet EXTRA...` in this process
// and returns its exit status (0, or 1 for a run that failed but wrote its file, e.g. an
// integration failure in simulate). progress(done, total) is called after each point of a
// sweep (bifurcation, map); an exception it raises stops the sweep and is raised here.
int run(const std::string& command, const std::string& file, const Overrides& overrides, const std::string& output,
        const std::vector<std::string>& extra, const py::object& progress) {
  std::vector<std::string> words = {"tether", command};
  for (std::string& w : case_words(file, overrides)) words.push_back(std::move(w));
  for (const char* w : {"-o", output.c_str(), "--quiet"}) words.emplace_back(w);
  words.insert(words.end(), extra.begin(), extra.end());
  const std::vector<const char*> argv = pointers(words);
  const int argc = static_cast<int>(words.size());

  std::exception_ptr callback_error;
  tether::sweep::PointCallback on_point;
  if (!progress.is_none()) {
    on_point = [&](std::size_t done, std::size_t total) {  // on a worker thread
      const py::gil_scoped_acquire gil;
      if (callback_error) return;
      try {
        progress(done, total);
      } catch (...) {
        callback_error = std::current_exception();
        tether::sweep::request_stop(SIGINT);
      }
    };
  }
  using Sweep = int (*)(int, const char* const*, const tether::sweep::PointCallback&);
  const Sweep sweep = command == "bifurcation" ? tether::commands::bifurcation
                      : command == "map"       ? tether::commands::map
                                               : nullptr;
  const Command single = sweep ? nullptr : find_command(command);
  const bool main_thread = on_main_thread();

  tether::commands::Failure failure{0, ""};
  int status = 0, sig = 0;
  {
    const py::gil_scoped_release release;
    std::optional<tether::sweep::StopOnSignal> stop;  // signal handlers belong to the main thread
    if (main_thread) stop.emplace();
    try {
      status = single ? single(argc, argv.data()) : sweep(argc, argv.data(), on_point);
    } catch (const tether::sweep::Interrupted&) {
    } catch (...) {
      failure = tether::commands::current_failure();
    }
    sig = tether::sweep::stop_signal();
  }  // the interpreter's signal handlers are back
  if (callback_error) std::rethrow_exception(callback_error);
  if (sig != 0) {
    std::raise(sig);  // now to the interpreter's handler (or the default action: SIGTERM)
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    PyErr_SetString(PyExc_KeyboardInterrupt, ("tether " + command + " interrupted by signal " +
                                              std::to_string(sig)).c_str());
    throw py::error_already_set();
  }
  if (failure.status == 2) throw py::value_error(failure.message);  // refused before anything ran
  if (failure.status != 0) throw std::runtime_error(failure.message);
  return status;
}

// The periods `tether simulate` prints (periods.hpp): the mean spacing of the upward zero
// crossings of y, or of dy/dt.
std::optional<double> period(const std::vector<double>& t, const std::vector<double>& y, bool of_derivative) {
  return tether::mean_period(tether::upward_crossings(t, of_derivative ? tether::derivative(t, y) : y));
}

}  // namespace

PYBIND11_MODULE(_tether, m) {
  m.doc() = "tether's compiled core: the command line's case parser and subcommands, run in-process";
  m.attr("version") = tether::version;
  m.attr("git_commit") = tether::git_commit;
  m.def("keys", &keys, "(name, kind, unit, meaning, allowed range, default) of every case key");
  m.def("resolve", &resolve, py::arg("file"), py::arg("overrides"),
        "every key's value (as text) of the case: case file, then overrides, validated as by the command line");
  m.def("period", &period, py::arg("t"), py::arg("y"), py::arg("of_derivative") = false,
        "mean period from the upward zero crossings of y (or dy/dt), as tether simulate reports it; None if < 2");
  m.def("run", &run, py::arg("command"), py::arg("file"), py::arg("overrides"), py::arg("output"),
        py::arg("extra") = std::vector<std::string>{}, py::arg("progress") = py::none(),
        "runs `tether COMMAND` in-process into OUTPUT (GIL released); returns its exit status");
}

#pragma once
// Self-describing HDF5 result files (architecture.md "Results: HDF5").
//
// - Root attributes: software, version, git_commit, command_line, created_utc, model.
// - /parameters: every resolved case key as an attribute "section.key", with its unit
//   in "section.key.units".
// - Every dataset carries `units` and `long_name`; its dimensions are HDF5 dimension
//   scales, so xarray.open_dataset(f, engine="h5netcdf", group=...) opens it directly.
// - Atomic: everything is written to "<path>.tmp-<pid>" and renamed to <path> by
//   commit(). A ResultFile destroyed without commit() removes its temporary, so a crash
//   or an error never leaves a truncated file under the final name; SIGINT, SIGTERM and
//   SIGHUP remove it too, and temporaries of processes that are gone (kill -9) are removed
//   when the next run opens the same output. Without `overwrite`, commit() refuses to
//   replace a file that appeared under the final name during the run.
#include <H5Cpp.h>

#include <Eigen/Core>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "tether/case.hpp"
#include "tether/work_counters.hpp"

namespace tether {

// A request whose output cannot be written, found before anything ran (exit status 2).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A write that failed while or after the run (exit status 1): no file under the final name.
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Turns HDF5's automatic error-stack printing off (H5::Exception::dontPrint) and keeps,
// instead, the operating system's reason from the stack of the last failed HDF5 call.
void quiet_hdf5_errors();
// One line for an HDF5 exception: its detail message, the OS's reason when the stack had one
// (e.g. "No space left on device"), and which output was therefore not written.
std::string describe_hdf5_failure(const H5::Exception& e);
// Whether an HDF5 call has failed in this process. A file whose writes failed is left open
// (closing it again crashes HDF5 1.10), and so is the library's clean-up at exit: such a
// process must end with std::_Exit after flushing its own output.
bool hdf5_failure_seen();

struct Provenance {
  std::string command_line;
  std::string model;
};

// Throws OutputError when `path` exists and overwriting was not asked for, when it is a
// directory or not a regular file (even with `overwrite`), or when its directory is missing
// or not writable (with the OS's reason). Call it before any computation so that a long run
// never ends in a refused write.
void check_output_path(const std::string& path, bool overwrite);

// The files beside `path` named "<its file name><infix><digits>", with their numbers: the
// temporaries "<out>.tmp-<pid>" and the checkpoints "<out>.checkpoint.<rank>".
std::vector<std::pair<std::string, long>> numbered_siblings(const std::string& path, const std::string& infix);

// A 1-D or 2-D dataset that grows along its first dimension, written in chunks so a long
// time series is never held whole in memory.
class SeriesWriter {
 public:
  SeriesWriter(H5::DataSet dataset, hsize_t columns, hsize_t buffer_rows);
  ~SeriesWriter();
  SeriesWriter(SeriesWriter&&) noexcept = default;
  void append(double value);                              // for 1 column
  void append(const Eigen::Ref<const Eigen::VectorXd>& row);  // for `columns` values
  void flush();
  hsize_t rows() const { return written_ + buffered_rows(); }

 private:
  hsize_t buffered_rows() const { return buffer_.size() / columns_; }
  H5::DataSet dataset_;
  hsize_t columns_;
  hsize_t buffer_rows_;
  hsize_t written_ = 0;
  std::vector<double> buffer_;
};

class ResultFile {
 public:
  ResultFile(const std::string& path, bool overwrite);
  ~ResultFile();
  ResultFile(const ResultFile&) = delete;
  ResultFile& operator=(const ResultFile&) = delete;

  void write_provenance(const Provenance& p);
  void write_parameters(const Case& c);
  void set_attribute(const std::string& object, const std::string& name, const std::string& value);
  void set_attribute(const std::string& object, const std::string& name, double value);
  // The work counters as 64-bit integer attributes of `object`: rhs_calls, accepted_steps,
  // rejected_steps, jacobian_evaluations, factorisations, each with "<name>.units" = "1".
  void write_work_counters(const std::string& object, const WorkCounters& work);

  // A coordinate: a 1-D dataset that is its own dimension scale.
  void write_coordinate(const std::string& path, const std::vector<double>& values, const std::string& units,
                        const std::string& long_name);
  // Data over the given coordinates (paths of existing scales), one per dimension.
  void write_vector(const std::string& path, const std::vector<double>& values, const std::string& units,
                    const std::string& long_name, const std::string& dim);
  void write_matrix(const std::string& path, const Eigen::MatrixXd& values, const std::string& units,
                    const std::string& long_name, const std::string& dim0, const std::string& dim1);
  void write_ints(const std::string& path, const std::vector<int>& values, const std::string& long_name,
                  const std::string& dim);
  // Counts: 64-bit integers with units "1".
  void write_counts(const std::string& path, const std::vector<std::int64_t>& values, const std::string& long_name,
                    const std::string& dim);
  void write_strings(const std::string& path, const std::vector<std::string>& values, const std::string& long_name,
                     const std::string& dim);

  // Growing datasets: an unlimited coordinate and series attached to it.
  SeriesWriter coordinate_series(const std::string& path, const std::string& units, const std::string& long_name);
  SeriesWriter series(const std::string& path, const std::string& units, const std::string& long_name,
                      const std::string& dim);
  SeriesWriter matrix_series(const std::string& path, const std::string& units, const std::string& long_name,
                             const std::string& dim0, const std::string& dim1, hsize_t columns);

  H5::H5File& file() { return *file_; }
  const std::string& path() const { return path_; }
  // Flushes, closes and renames the temporary to the final path; without `overwrite` the
  // rename refuses to replace a file that appeared there meanwhile (WriteError).
  void commit();

 private:
  void group_for(const std::string& dataset_path);
  // A 1-D dataset of `values`, stored as `type`, described and attached to the scale `dim`.
  template <class Value>
  void write_1d(const std::string& path, const std::vector<Value>& values, const H5::PredType& type,
                const std::string& units, const std::string& long_name, const std::string& dim);
  template <class Value>
  void put_object_attribute(const std::string& object, const std::string& name, const Value& value);
  H5::DataSet create_growing(const std::string& path, hsize_t columns);
  void describe(H5::DataSet& ds, const std::string& units, const std::string& long_name);
  void attach(H5::DataSet& ds, const std::string& scale_path, unsigned index);

  std::string path_;
  std::string temp_path_;
  bool overwrite_;
  // Held by pointer so that a file whose writes failed is never closed again: a second
  // H5Fclose of a file whose close failed crashes HDF5 1.10.
  std::unique_ptr<H5::H5File> file_;
  bool committed_ = false;
};

}  // namespace tether

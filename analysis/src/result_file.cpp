#include "tether/analysis/result_file.hpp"

#include <H5DSpublic.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "tether/version.hpp"

namespace tether {

namespace {
constexpr hsize_t default_buffer_rows = 4096;

H5::StrType string_type() { return H5::StrType(H5::PredType::C_S1, H5T_VARIABLE); }

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buf;
}

template <class Object>
void put_attribute(Object& obj, const std::string& name, const std::string& value) {
  if (obj.attrExists(name)) obj.removeAttr(name);
  H5::Attribute a = obj.createAttribute(name, string_type(), H5::DataSpace(H5S_SCALAR));
  a.write(string_type(), value);
}
template <class Object>
void put_attribute(Object& obj, const std::string& name, std::int64_t value) {
  if (obj.attrExists(name)) obj.removeAttr(name);
  H5::Attribute a = obj.createAttribute(name, H5::PredType::NATIVE_INT64, H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_INT64, &value);
}
template <class Object>
void put_attribute(Object& obj, const std::string& name, double value) {
  if (obj.attrExists(name)) obj.removeAttr(name);
  H5::Attribute a = obj.createAttribute(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_DOUBLE, &value);
}

namespace fs = std::filesystem;

// ---- HDF5 errors ------------------------------------------------------------------------

std::string hdf5_os_reason;      // from the last failed HDF5 call whose stack named one
bool hdf5_failed = false;        // an HDF5 call failed: open files may be half-written
std::string unwritten_output;    // the final path of the last ResultFile destroyed uncommitted

// HDF5's file drivers put the OS's reason into their message as "error message = '...'".
herr_t find_os_reason(unsigned, const H5E_error2_t* e, void* found) {
  const std::string desc = e->desc ? e->desc : "";
  const std::string tag = "error message = '";
  const std::size_t at = desc.find(tag);
  if (at == std::string::npos) return 0;
  const std::size_t end = desc.find('\'', at + tag.size());
  *static_cast<std::string*>(found) = desc.substr(at + tag.size(), end - at - tag.size());
  return 1;  // the innermost one is enough
}

herr_t record_error_stack(hid_t stack, void*) {
  hdf5_failed = true;
  std::string reason;
  H5Ewalk2(stack, H5E_WALK_UPWARD, find_os_reason, &reason);
  if (!reason.empty()) hdf5_os_reason = reason;
  return 0;
}

// ---- temporaries ----------------------------------------------------------------------------

// The temporary a signal must remove: a fixed buffer, since the handler may not allocate.
char signal_temp[4096];
volatile sig_atomic_t signal_temp_armed = 0;

void remove_temp_and_die(int sig) {
  if (signal_temp_armed) ::unlink(signal_temp);
  ::raise(sig);  // the default action again (SA_RESETHAND): the exit status says which signal
}

void arm_signal_cleanup(const std::string& temp) {
  signal_temp_armed = 0;
  if (temp.size() >= sizeof signal_temp) return;
  std::memcpy(signal_temp, temp.c_str(), temp.size() + 1);
  signal_temp_armed = 1;
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    sigaction(sig, nullptr, &old);
    if (old.sa_handler != SIG_DFL) continue;  // e.g. the sweep driver's own graceful stop
    struct sigaction sa {};
    sa.sa_handler = remove_temp_and_die;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND | SA_NODEFER;
    sigaction(sig, &sa, nullptr);
  }
}

// Removes "<name>.tmp-<pid>" beside `path` for every pid that is no longer running: what a
// kill -9 or a power cut left behind.
void remove_stale_temporaries(const std::string& path) {
  for (const auto& [file, pid] : numbered_siblings(path, ".tmp-")) {
    std::error_code ec;
    if (pid != ::getpid() && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) fs::remove(file, ec);
  }
}

}  // namespace

void quiet_hdf5_errors() {
  // No flush of open files at exit: a file whose writes failed would be closed again there.
  // Every complete file has been closed by commit() by then.
  H5dont_atexit();
  H5::Exception::dontPrint();
  H5Eset_auto2(H5E_DEFAULT, record_error_stack, nullptr);
}

std::string describe_hdf5_failure(const H5::Exception& e) {
  std::string s = "HDF5: " + e.getDetailMsg();
  if (!hdf5_os_reason.empty()) s += ": " + hdf5_os_reason;
  if (!unwritten_output.empty()) s += "; " + unwritten_output + " was not written (its temporary was removed)";
  return s;
}

bool hdf5_failure_seen() { return hdf5_failed; }

std::vector<std::pair<std::string, long>> numbered_siblings(const std::string& path, const std::string& infix) {
  const fs::path out(path);
  const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  const std::string prefix = out.filename().string() + infix;
  std::vector<std::pair<std::string, long>> found;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    found.emplace_back(e.path().string(), std::stol(digits));
  }
  return found;
}

void check_output_path(const std::string& path, bool overwrite) {
  if (path.empty()) throw OutputError("output path is empty");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)
    throw OutputError("cannot check output path " + path + ": " + ec.message());
  if (fs::is_directory(st)) throw OutputError("output path " + path + " is a directory; give a file name");
  if (fs::exists(st) && !fs::is_regular_file(st))
    throw OutputError("output path " + path + " exists and is not a regular file");
  if (fs::exists(st) && !overwrite) throw OutputError("output file " + path + " exists; pass --force to overwrite it");
  const fs::path dir = fs::absolute(path, ec).parent_path();
  if (ec || !fs::is_directory(dir)) throw OutputError("output directory " + dir.string() + " does not exist");
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw OutputError("output directory " + dir.string() + " is not writable: " + std::strerror(errno));
}

SeriesWriter::SeriesWriter(H5::DataSet dataset, hsize_t columns, hsize_t buffer_rows)
    : dataset_(std::move(dataset)), columns_(columns), buffer_rows_(buffer_rows) {
  buffer_.reserve(columns_ * buffer_rows_);
}

SeriesWriter::~SeriesWriter() {
  try {
    if (dataset_.getId() > 0) flush();
  } catch (...) {  // destructors must not throw; the file is then left uncommitted
  }
}

void SeriesWriter::append(double value) {
  buffer_.push_back(value);
  if (buffered_rows() >= buffer_rows_) flush();
}

void SeriesWriter::append(const Eigen::Ref<const Eigen::VectorXd>& row) {
  if (static_cast<hsize_t>(row.size()) != columns_) throw OutputError("series row has the wrong length");
  buffer_.insert(buffer_.end(), row.data(), row.data() + row.size());
  if (buffered_rows() >= buffer_rows_) flush();
}

void SeriesWriter::flush() {
  const hsize_t k = buffered_rows();
  if (k == 0) return;
  const int rank = columns_ == 1 ? 1 : 2;
  const hsize_t new_size[2] = {written_ + k, columns_};
  dataset_.extend(new_size);
  H5::DataSpace file_space = dataset_.getSpace();
  const hsize_t offset[2] = {written_, 0}, count[2] = {k, columns_};
  file_space.selectHyperslab(H5S_SELECT_SET, count, offset);
  H5::DataSpace memory_space(rank, count);
  dataset_.write(buffer_.data(), H5::PredType::NATIVE_DOUBLE, memory_space, file_space);
  written_ += k;
  buffer_.clear();
}

namespace {
std::string checked_temp_path(const std::string& path, bool overwrite) {
  check_output_path(path, overwrite);
  remove_stale_temporaries(path);
  const std::string temp = path + ".tmp-" + std::to_string(::getpid());
  unwritten_output.clear();
  arm_signal_cleanup(temp);
  return temp;
}

// The temporary, created; if that fails, nothing is left and the failure names the output.
std::unique_ptr<H5::H5File> create_temporary(const std::string& temp, const std::string& path) {
  try {
    return std::make_unique<H5::H5File>(temp, H5F_ACC_TRUNC);
  } catch (...) {
    signal_temp_armed = 0;
    std::remove(temp.c_str());
    unwritten_output = path;
    throw;
  }
}

}  // namespace

ResultFile::ResultFile(const std::string& path, bool overwrite)
    : path_(path),
      temp_path_(checked_temp_path(path, overwrite)),
      overwrite_(overwrite),
      file_(create_temporary(temp_path_, path_)) {}

ResultFile::~ResultFile() {
  signal_temp_armed = 0;
  if (committed_) return;
  if (hdf5_failed) {
    (void)file_.release();  // closing again could crash HDF5; the process is about to report and exit
  } else {
    try {
      file_->close();
    } catch (...) {
    }
  }
  std::remove(temp_path_.c_str());
  unwritten_output = path_;
}

void ResultFile::commit() {
  file_->flush(H5F_SCOPE_GLOBAL);
  file_->close();
  if (overwrite_) {
    if (::rename(temp_path_.c_str(), path_.c_str()) != 0)
      throw WriteError("cannot rename " + temp_path_ + " to " + path_ + ": " + std::strerror(errno));
  } else if (::renameat2(AT_FDCWD, temp_path_.c_str(), AT_FDCWD, path_.c_str(), RENAME_NOREPLACE) != 0) {
    int err = errno;
    if (err == EINVAL || err == ENOSYS) {  // a file system without RENAME_NOREPLACE: link() also refuses
      err = ::link(temp_path_.c_str(), path_.c_str()) == 0 ? 0 : errno;
      if (err == 0) ::unlink(temp_path_.c_str());
    }
    if (err == EEXIST)
      throw WriteError("output file " + path_ + " appeared during the run and was not replaced (pass --force to "
                       "overwrite it); this run's result was discarded");
    if (err != 0) throw WriteError("cannot rename " + temp_path_ + " to " + path_ + ": " + std::strerror(err));
  }
  committed_ = true;
  signal_temp_armed = 0;
}

void ResultFile::write_provenance(const Provenance& p) {
  H5::Group root = file_->openGroup("/");
  put_attribute(root, "software", std::string("tether"));
  put_attribute(root, "version", std::string(version));
  put_attribute(root, "git_commit", std::string(git_commit));
  put_attribute(root, "command_line", p.command_line);
  put_attribute(root, "created_utc", utc_now());
  put_attribute(root, "model", p.model);
}

void ResultFile::write_parameters(const Case& c) {
  H5::Group g = file_->createGroup("/parameters");
  for (const KeySpec& k : case_keys()) {
    const std::string value = k.get(c);
    if (k.kind == KeySpec::Kind::real || k.kind == KeySpec::Kind::integer)
      put_attribute(g, k.full_name(), std::strtod(value.c_str(), nullptr));
    else
      put_attribute(g, k.full_name(), value);
    put_attribute(g, k.full_name() + ".units", k.unit);
  }
}

template <class Value>
void ResultFile::put_object_attribute(const std::string& object, const std::string& name, const Value& value) {
  if (object != "/" && file_->childObjType(object) == H5O_TYPE_DATASET) {
    H5::DataSet d = file_->openDataSet(object);
    put_attribute(d, name, value);
  } else {
    H5::Group g = file_->openGroup(object);
    put_attribute(g, name, value);
  }
}

void ResultFile::set_attribute(const std::string& object, const std::string& name, const std::string& value) {
  put_object_attribute(object, name, value);
}

void ResultFile::write_work_counters(const std::string& object, const WorkCounters& work) {
  const std::pair<const char*, std::int64_t> counts[] = {{"rhs_calls", work.rhs_calls},
                                                         {"accepted_steps", work.accepted_steps},
                                                         {"rejected_steps", work.rejected_steps},
                                                         {"jacobian_evaluations", work.jacobian_evaluations},
                                                         {"factorisations", work.factorisations}};
  for (const auto& [name, value] : counts) {
    put_object_attribute(object, name, value);
    put_object_attribute(object, std::string(name) + ".units", std::string("1"));
  }
}

void ResultFile::set_attribute(const std::string& object, const std::string& name, double value) {
  put_object_attribute(object, name, value);
}

void ResultFile::group_for(const std::string& dataset_path) {
  // Creates every missing group along the path.
  std::size_t pos = 0;
  while ((pos = dataset_path.find('/', pos + 1)) != std::string::npos) {
    const std::string group = dataset_path.substr(0, pos);
    if (!file_->nameExists(group)) file_->createGroup(group);
  }
}

void ResultFile::describe(H5::DataSet& ds, const std::string& units, const std::string& long_name) {
  if (!units.empty()) put_attribute(ds, "units", units);
  put_attribute(ds, "long_name", long_name);
}

void ResultFile::attach(H5::DataSet& ds, const std::string& scale_path, unsigned index) {
  H5::DataSet scale = file_->openDataSet(scale_path);
  if (H5DSattach_scale(ds.getId(), scale.getId(), index) < 0)
    throw OutputError("cannot attach dimension scale " + scale_path);
}

void ResultFile::write_coordinate(const std::string& path, const std::vector<double>& values, const std::string& units,
                                  const std::string& long_name) {
  group_for(path);
  const hsize_t n = values.size();
  H5::DataSet ds = file_->createDataSet(path, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, &n));
  if (n) ds.write(values.data(), H5::PredType::NATIVE_DOUBLE);
  describe(ds, units, long_name);
  H5DSset_scale(ds.getId(), path.substr(path.rfind('/') + 1).c_str());
}

template <class Value>
void ResultFile::write_1d(const std::string& path, const std::vector<Value>& values, const H5::PredType& type,
                          const std::string& units, const std::string& long_name, const std::string& dim) {
  group_for(path);
  const hsize_t n = values.size();
  H5::DataSet ds = file_->createDataSet(path, type, H5::DataSpace(1, &n));
  if (n) ds.write(values.data(), type);
  describe(ds, units, long_name);
  attach(ds, dim, 0);
}

void ResultFile::write_vector(const std::string& path, const std::vector<double>& values, const std::string& units,
                              const std::string& long_name, const std::string& dim) {
  write_1d(path, values, H5::PredType::NATIVE_DOUBLE, units, long_name, dim);
}

void ResultFile::write_matrix(const std::string& path, const Eigen::MatrixXd& values, const std::string& units,
                              const std::string& long_name, const std::string& dim0, const std::string& dim1) {
  group_for(path);
  const hsize_t dims[2] = {static_cast<hsize_t>(values.rows()), static_cast<hsize_t>(values.cols())};
  H5::DataSet ds = file_->createDataSet(path, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(2, dims));
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = values;
  if (values.size()) ds.write(row_major.data(), H5::PredType::NATIVE_DOUBLE);
  describe(ds, units, long_name);
  attach(ds, dim0, 0);
  attach(ds, dim1, 1);
}

void ResultFile::write_ints(const std::string& path, const std::vector<int>& values, const std::string& long_name,
                            const std::string& dim) {
  write_1d(path, values, H5::PredType::NATIVE_INT, "", long_name, dim);
}

void ResultFile::write_counts(const std::string& path, const std::vector<std::int64_t>& values,
                              const std::string& long_name, const std::string& dim) {
  write_1d(path, values, H5::PredType::NATIVE_INT64, "1", long_name, dim);
}

void ResultFile::write_strings(const std::string& path, const std::vector<std::string>& values,
                               const std::string& long_name, const std::string& dim) {
  group_for(path);
  const hsize_t n = values.size();
  std::vector<const char*> pointers;
  for (const std::string& s : values) pointers.push_back(s.c_str());
  H5::DataSet ds = file_->createDataSet(path, string_type(), H5::DataSpace(1, &n));
  if (n) ds.write(pointers.data(), string_type());
  describe(ds, "", long_name);
  attach(ds, dim, 0);
}

H5::DataSet ResultFile::create_growing(const std::string& path, hsize_t columns) {
  group_for(path);
  const int rank = columns == 1 ? 1 : 2;
  const hsize_t dims[2] = {0, columns}, max_dims[2] = {H5S_UNLIMITED, columns};
  const hsize_t chunk[2] = {std::max<hsize_t>(1, std::min<hsize_t>(default_buffer_rows, 65536 / columns)), columns};
  H5::DSetCreatPropList props;
  props.setChunk(rank, chunk);
  return file_->createDataSet(path, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(rank, dims, max_dims), props);
}

SeriesWriter ResultFile::coordinate_series(const std::string& path, const std::string& units,
                                           const std::string& long_name) {
  H5::DataSet ds = create_growing(path, 1);
  describe(ds, units, long_name);
  H5DSset_scale(ds.getId(), path.substr(path.rfind('/') + 1).c_str());
  return SeriesWriter(ds, 1, default_buffer_rows);
}

SeriesWriter ResultFile::series(const std::string& path, const std::string& units, const std::string& long_name,
                                const std::string& dim) {
  H5::DataSet ds = create_growing(path, 1);
  describe(ds, units, long_name);
  attach(ds, dim, 0);
  return SeriesWriter(ds, 1, default_buffer_rows);
}

SeriesWriter ResultFile::matrix_series(const std::string& path, const std::string& units,
                                       const std::string& long_name, const std::string& dim0,
                                       const std::string& dim1, hsize_t columns) {
  H5::DataSet ds = create_growing(path, columns);
  describe(ds, units, long_name);
  attach(ds, dim0, 0);
  attach(ds, dim1, 1);
  return SeriesWriter(ds, columns, std::max<hsize_t>(1, default_buffer_rows * 8 / columns));
}

}  // namespace tether

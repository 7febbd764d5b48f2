#include "map_task.hpp"

#include <H5Cpp.h>
#include <H5DSpublic.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "../cli/options.hpp"
#include "work_columns.hpp"
#include "tether/analysis/chaos_indicators.hpp"
#include "tether/analysis/status.hpp"
#include "tether/models/full_model.hpp"
#include "tether/models/reduced_model.hpp"
#include "tether/settings.hpp"

namespace tether::sweep {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double pi = std::numbers::pi;

std::string encode(const MapRecord& r) {
  PayloadWriter w;
  w.put(r.index);
  w.put(r.status);
  w.put(r.x);
  w.put(r.y);
  w.put(r.megno);
  w.put(r.sali);
  w.put(r.lyapunov);
  w.put(r.tumbled);
  w.put(r.max_pitch);
  w.put(r.slack_fraction);
  w.put(r.message);
  w.put(r.work);
  return std::move(w.bytes());
}

MapRecord decode_record(const char* data, std::size_t size) {
  PayloadReader in(data, size);
  MapRecord r;
  in.get(r.index);
  in.get(r.status);
  in.get(r.x);
  in.get(r.y);
  in.get(r.megno);
  in.get(r.sali);
  in.get(r.lyapunov);
  in.get(r.tumbled);
  in.get(r.max_pitch);
  in.get(r.slack_fraction);
  in.get(r.message);
  in.get(r.work);
  in.finish();
  return r;
}

bool slack(const ReducedModel& m, const State& x, double t) { return m.tension(x, t) <= 0.0; }
bool slack(const FullModel& m, const State& x, double) { return (m.tensions(x).array() <= 0.0).any(); }

// The pitch excursion and slack time along the indicator run (map_task.hpp).
template <class Model>
struct Excursion {
  const Model* model;
  bool started = false;
  double pitch = 0.0, unwrapped = 0.0, max_abs = 0.0;
  double t_first = 0.0, t_last = 0.0, slack_time = 0.0;
  void operator()(double t, const State& x) {
    const double p = model->pitch(x, t);
    if (!started) {
      started = true;
      unwrapped = p;
      t_first = t;
    } else {
      unwrapped += std::remainder(p - pitch, 2.0 * pi);
      if (slack(*model, x, t)) slack_time += t - t_last;
    }
    pitch = p;
    t_last = t;
    max_abs = std::max(max_abs, std::abs(unwrapped));
  }
};

template <class Model>
std::optional<MapRecord> compute_point(const Case& c, MapRecord r) {
  try {
    const Model model = Model::from_case(c);
    const double period = model.parameters().orbit.period();
    const Interruptible<Model> sys{&model};
    const State x0 = model.initial_state(c.initial.pitch, c.initial.pitch_rate);
    Excursion<Model> excursion{&model};
    analysis::ChaosOptions options;
    options.transient_time = static_cast<double>(c.analysis.transient_orbits) * period;
    options.total_time = lyapunov_duration(c, period);
    options.renormalisation_interval = renormalisation_interval(c, period);
    options.history_stride = std::numeric_limits<long>::max();  // only the final values are kept
    options.observer = [&excursion](double t, const State& x) { excursion(t, x); };
    const analysis::ChaosResult result = analysis::chaos_indicators(sys, x0, 0.0, integrator_settings(c), options);
    if (stopping()) return std::nullopt;
    r.work = result.work;
    r.status = static_cast<std::int32_t>(result.status);
    if (result.status != analysis::Status::ok) r.message = result.message;
    r.megno = result.megno;
    r.sali = result.sali;
    r.lyapunov = result.lyapunov;
    if (excursion.started) {
      r.max_pitch = excursion.max_abs;
      r.tumbled = excursion.max_abs > pi;
      const double span = excursion.t_last - excursion.t_first;
      r.slack_fraction = span > 0.0 ? excursion.slack_time / span : 0.0;
    }
  } catch (const std::exception& e) {
    if (stopping()) return std::nullopt;
    r.status = static_cast<std::int32_t>(analysis::Status::invalid_argument);
    r.message = e.what();
  }
  return r;
}

PointOutcome outcome(const MapRecord& r) {
  PointOutcome o;
  o.index = r.index;
  o.status = r.status;
  o.message = r.message;
  o.work = r.work;
  o.payload = encode(r);
  return o;
}

// ---- the /map group ---------------------------------------------------------------------------

const std::string group = "/map/";

// A y × x dataset of ints, counts or strings (ResultFile writes 2-D doubles only), with units
// (not for strings), long_name and both dimension scales, as ResultFile's own datasets have.
template <class T>
void write_grid(ResultFile& out, const std::string& path, const std::vector<T>& values, const H5::DataType& type,
                const std::string& units, const std::string& long_name, const std::string& dim0,
                const std::string& dim1, hsize_t rows, hsize_t cols) {
  const hsize_t dims[2] = {rows, cols};
  H5::DataSet ds = out.file().createDataSet(path, type, H5::DataSpace(2, dims));
  if (!values.empty()) ds.write(values.data(), type);
  const H5::StrType text(H5::PredType::C_S1, H5T_VARIABLE);
  if (!units.empty()) ds.createAttribute("units", text, H5::DataSpace(H5S_SCALAR)).write(text, units);
  ds.createAttribute("long_name", text, H5::DataSpace(H5S_SCALAR)).write(text, long_name);
  const H5::DataSet y = out.file().openDataSet(dim0), x = out.file().openDataSet(dim1);
  H5DSattach_scale(ds.getId(), y.getId(), 0);
  H5DSattach_scale(ds.getId(), x.getId(), 1);
}

std::vector<double> axis_values(const Grid& g) {
  std::vector<double> v;
  for (std::size_t i = 0; i < g.size(); ++i) v.push_back(g.value(i));
  return v;
}

std::string string_attribute(const H5::H5Object& o, const std::string& name) {
  if (!o.attrExists(name)) throw OutputError("attribute " + name + " is missing");
  H5::Attribute a = o.openAttribute(name);
  std::string s;
  a.read(a.getStrType(), s);
  return s;
}

template <class T>
std::vector<T> read_all(const H5::H5File& f, const std::string& path, const H5::DataType& type, std::size_t n) {
  const H5::DataSet ds = f.openDataSet(path);
  if (static_cast<std::size_t>(ds.getSpace().getSimpleExtentNpoints()) != n)
    throw OutputError("its " + path + " has " + std::to_string(ds.getSpace().getSimpleExtentNpoints()) +
                      " values, expected " + std::to_string(n));
  std::vector<T> v(n);
  if (n) ds.read(v.data(), type);
  return v;
}

}  // namespace

Grid parse_map_axis(const std::string& flag, const std::string& text, const Case& base) {
  std::vector<std::string> parts;
  for (std::size_t begin = 0;;) {
    const std::size_t end = text.find(':', begin);
    parts.push_back(text.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  if (parts.size() != 4)
    throw cli::UsageError(flag + " = " + text +
                          " is not allowed: expected KEY:FROM:TO:N, e.g. orbit.eccentricity:0:0.4:41");
  const std::string& key = parts[0];
  const KeySpec* spec = find_key(key);
  const bool grid_key = spec && spec->section == "analysis" && (spec->name == "from" || spec->name == "to");
  if (!spec || spec->kind != KeySpec::Kind::real || grid_key)
    throw CaseError(flag + " = " + text + " is not allowed: its key " + key +
                    " is not a real-valued case key of the model, orbit or run"
                    " (e.g. orbit.eccentricity, initial.pitch)");
  Grid g;
  g.parameter = key;
  g.from = cli::real_option(flag + " FROM", parts[1]);
  g.to = cli::real_option(flag + " TO", parts[2]);
  g.count = static_cast<std::size_t>(cli::integer_option(flag + " N", parts[3], 1, 10000000));
  for (const std::string* end : {&parts[1], &parts[2]}) {
    Case c = base;
    try {
      set_case_value(c, key, *end);
    } catch (const CaseError& e) {
      throw CaseError(std::string(e.what()) + " (" + flag + ")");
    }
  }
  return g;
}

MapTask::MapTask(const Case& c, const Grid& x, const Grid& y) : case_(c) {
  meta_.x = x;
  meta_.y = y;
  const std::size_t nx = x.size(), ny = y.size();
  meta_.case_hash = sweep_hash("tether map sweep", case_, {&meta_.x, &meta_.y});
  meta_.transient_orbits = case_.analysis.transient_orbits;
  if (meta_.x.parameter == meta_.y.parameter)
    throw cli::UsageError("--map.x and --map.y are both " + meta_.x.parameter + ": expected two different keys");
  if (!(static_cast<double>(nx) * static_cast<double>(ny) <= 1e7))
    throw cli::UsageError("--map.x and --map.y make " + std::to_string(nx) + " x " + std::to_string(ny) +
                          " points, expected at most 1e7");
  for (const std::size_t iy : {std::size_t{0}, ny - 1})
    for (const std::size_t ix : {std::size_t{0}, nx - 1}) {
      const std::size_t corner = iy * nx + ix;
      try {
        (void)point_case(corner);
      } catch (const CaseError& e) {
        throw CaseError(std::string(e.what()) + " (the corner " + where(static_cast<std::int64_t>(corner)) +
                        " of --map.x and --map.y)");
      }
    }
}

Case MapTask::point_case(std::size_t index) const {
  Case c = case_;
  set_case_value(c, meta_.x.parameter, exact_text(meta_.x.value(index % meta_.x.size())));
  set_case_value(c, meta_.y.parameter, exact_text(meta_.y.value(index / meta_.x.size())));
  validate(c);
  return c;
}

CheckpointHeader MapTask::checkpoint_header() const {
  return CheckpointHeader{meta_.case_hash, static_cast<std::int64_t>(size()), 0, "tether map", 1};
}

std::string MapTask::where(std::int64_t index) const {
  const auto i = static_cast<std::size_t>(index);
  char text[96];
  std::snprintf(text, sizeof text, "%.6g, %s = %.6g", meta_.x.value(i % meta_.x.size()), meta_.y.parameter.c_str(),
                meta_.y.value(i / meta_.x.size()));
  return meta_.x.parameter + " = " + text;
}

std::string MapTask::grid_text() const {
  return meta_.x.parameter + " x " + meta_.y.parameter + " (" + std::to_string(meta_.x.size()) + " x " +
         std::to_string(meta_.y.size()) + ")";
}

std::optional<PointOutcome> MapTask::compute(std::size_t index, const std::vector<double>*) const {
  MapRecord r;
  r.index = static_cast<std::int64_t>(index);
  r.x = meta_.x.value(index % meta_.x.size());
  r.y = meta_.y.value(index / meta_.x.size());
  std::optional<MapRecord> done;
  try {
    const Case c = point_case(index);
    done = c.model.type == ModelType::reduced ? compute_point<ReducedModel>(c, r) : compute_point<FullModel>(c, r);
  } catch (const CaseError& e) {  // an interior point the corners did not vouch for
    r.status = static_cast<std::int32_t>(analysis::Status::invalid_argument);
    r.message = e.what();
    done = r;
  }
  if (!done) return std::nullopt;
  return outcome(*done);
}

PointOutcome MapTask::decode(const char* payload, std::size_t size) const {
  return outcome(decode_record(payload, size));
}

void MapTask::write(ResultFile& out, const std::vector<PointOutcome>& points, const std::string& shard) const {
  std::vector<MapRecord> records;
  for (const PointOutcome& p : points) records.push_back(decode_record(p.payload.data(), p.payload.size()));
  MapMeta meta = meta_;
  meta.shard = shard;
  write_map(out, meta, records);
}

void write_map(ResultFile& out, const MapMeta& meta, const std::vector<MapRecord>& records) {
  const Grid &gx = meta.x, &gy = meta.y;
  const std::string xname = group + coordinate_name(gx.parameter), yname = group + coordinate_name(gy.parameter);
  const KeySpec* xkey = find_key(gx.parameter);
  const KeySpec* ykey = find_key(gy.parameter);
  out.write_coordinate(xname, axis_values(gx), xkey->unit, xkey->meaning + " (" + gx.parameter + ", the map's x key)");
  out.write_coordinate(yname, axis_values(gy), ykey->unit, ykey->meaning + " (" + gy.parameter + ", the map's y key)");
  // A shard holds only some points: the others are NaN, status -1.
  const auto rows = static_cast<Eigen::Index>(gy.size()), cols = static_cast<Eigen::Index>(gx.size());
  const std::size_t n = gx.size() * gy.size();
  Eigen::MatrixXd megno = Eigen::MatrixXd::Constant(rows, cols, nan), sali = megno, lyapunov = megno,
                  max_pitch = megno, slack_fraction = megno;
  std::vector<int> status(n, -1), tumbled(n, 0);
  std::vector<std::string> message(n);
  std::vector<WorkCounters> work(n);
  WorkCounters total;
  for (const MapRecord& r : records) {
    const auto i = static_cast<std::size_t>(r.index);
    const auto iy = static_cast<Eigen::Index>(i / gx.size()), ix = static_cast<Eigen::Index>(i % gx.size());
    megno(iy, ix) = r.megno;
    sali(iy, ix) = r.sali;
    lyapunov(iy, ix) = r.lyapunov;
    max_pitch(iy, ix) = r.max_pitch;
    slack_fraction(iy, ix) = r.slack_fraction;
    status[i] = r.status;
    tumbled[i] = r.tumbled;
    message[i] = r.message;
    work[i] = r.work;
    total += r.work;
  }
  out.write_matrix(group + "megno", megno, "1",
                   "MEGNO <Y>(T): 2 quasi-periodic, 0 periodic, growing as lambda1 T/2 when chaotic", yname, xname);
  out.write_matrix(group + "sali", sali, "1", "SALI(T): away from 0 regular, to round-off when chaotic", yname, xname);
  out.write_matrix(group + "lyapunov", lyapunov, "1/s", "finite-time largest Lyapunov exponent ln|delta(T)|/T", yname,
                   xname);
  out.write_matrix(group + "max_pitch", max_pitch, "rad", "max |pitch| over the indicator run (unwrapped)", yname,
                   xname);
  out.write_matrix(group + "slack_fraction", slack_fraction, "1",
                   "fraction of the indicator run's time with a slack segment (tension <= 0)", yname, xname);
  const hsize_t r = gy.size(), c = gx.size();
  write_grid(out, group + "tumbled", tumbled, H5::PredType::NATIVE_INT, "1",
             "1 when |pitch| passed pi (the tether went over the top)", yname, xname, r, c);
  write_grid(out, group + "status", status, H5::PredType::NATIVE_INT, "", "outcome of the grid point (flag_meanings)",
             yname, xname, r, c);
  {
    H5::DataSet ds = out.file().openDataSet(group + "status");
    const int flags[] = {-1, 0, 1, 2, 3};
    const hsize_t count = 5;
    ds.createAttribute("flag_values", H5::PredType::NATIVE_INT, H5::DataSpace(1, &count))
        .write(H5::PredType::NATIVE_INT, flags);
    const H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
    ds.createAttribute("flag_meanings", type, H5::DataSpace(H5S_SCALAR))
        .write(type, std::string("not_in_this_shard ok integration_failed not_converged invalid_argument"));
  }
  std::vector<const char*> text;
  for (const std::string& m : message) text.push_back(m.c_str());
  write_grid(out, group + "message", text, H5::StrType(H5::PredType::C_S1, H5T_VARIABLE), "",
             "why the point failed (empty when all is well)", yname, xname, r, c);
  for (const CountColumn& column : count_columns) {
    std::vector<std::int64_t> counts;
    for (const WorkCounters& w : work) counts.push_back(w.*column.field);
    write_grid(out, group + column.name, counts, H5::PredType::NATIVE_INT64, "1", column.long_name, yname, xname, r, c);
  }
  const std::string g = "/map";
  out.write_work_counters(g, total);
  out.set_attribute(g, "x", gx.parameter);
  out.set_attribute(g, "y", gy.parameter);
  out.set_attribute(g, "case_hash", hex(meta.case_hash));
  out.set_attribute(g, "points", static_cast<double>(n));
  out.set_attribute(g, "shard", meta.shard);
  out.set_attribute(g, "transient_orbits", static_cast<double>(meta.transient_orbits));
}

MapFile read_map(const std::string& path) {
  MapFile m;
  try {
    H5::Exception::dontPrint();
    const H5::H5File f(path, H5F_ACC_RDONLY);
    if (!f.nameExists("/map")) throw OutputError("it has no /map group");
    const H5::Group root = f.openGroup("/");
    const H5::Group g = f.openGroup("/map");
    m.model = root.attrExists("model") ? string_attribute(root, "model") : "";
    MapMeta& meta = m.meta;
    meta.x.parameter = string_attribute(g, "x");
    meta.y.parameter = string_attribute(g, "y");
    meta.case_hash = std::strtoull(string_attribute(g, "case_hash").c_str(), nullptr, 16);
    meta.shard = string_attribute(g, "shard");
    double transient = 0.0;
    g.openAttribute("transient_orbits").read(H5::PredType::NATIVE_DOUBLE, &transient);
    meta.transient_orbits = static_cast<std::int64_t>(transient);
    for (Grid* axis : {&meta.x, &meta.y}) {
      const H5::DataSet ds = f.openDataSet(group + coordinate_name(axis->parameter));
      axis->listed = read_all<double>(f, group + coordinate_name(axis->parameter), H5::PredType::NATIVE_DOUBLE,
                                      static_cast<std::size_t>(ds.getSpace().getSimpleExtentNpoints()));
    }
    const std::size_t n = meta.x.size() * meta.y.size();
    const H5::PredType& real = H5::PredType::NATIVE_DOUBLE;
    const std::vector<double> megno = read_all<double>(f, group + "megno", real, n),
                              sali = read_all<double>(f, group + "sali", real, n),
                              lyapunov = read_all<double>(f, group + "lyapunov", real, n),
                              max_pitch = read_all<double>(f, group + "max_pitch", real, n),
                              slack = read_all<double>(f, group + "slack_fraction", real, n);
    const std::vector<int> status = read_all<int>(f, group + "status", H5::PredType::NATIVE_INT, n),
                           tumbled = read_all<int>(f, group + "tumbled", H5::PredType::NATIVE_INT, n);
    const H5::StrType text(H5::PredType::C_S1, H5T_VARIABLE);
    std::vector<char*> message = read_all<char*>(f, group + "message", text, n);
    std::vector<std::vector<std::int64_t>> counts;
    for (const CountColumn& column : count_columns)
      counts.push_back(read_all<std::int64_t>(f, group + column.name, H5::PredType::NATIVE_INT64, n));
    for (std::size_t i = 0; i < n; ++i) {
      if (status[i] == -1) continue;
      MapRecord r;
      r.index = static_cast<std::int64_t>(i);
      r.status = status[i];
      r.x = meta.x.value(i % meta.x.size());
      r.y = meta.y.value(i / meta.x.size());
      r.megno = megno[i];
      r.sali = sali[i];
      r.lyapunov = lyapunov[i];
      r.tumbled = tumbled[i];
      r.max_pitch = max_pitch[i];
      r.slack_fraction = slack[i];
      r.message = message[i] ? message[i] : "";
      for (std::size_t k = 0; k < counts.size(); ++k) r.work.*count_columns[k].field = counts[k][i];
      m.records.push_back(std::move(r));
    }
    const H5::DataSet ds = f.openDataSet(group + "message");
    H5Dvlen_reclaim(text.getId(), ds.getSpace().getId(), H5P_DEFAULT, message.data());
  } catch (const H5::Exception& e) {
    throw OutputError("cannot read " + path + " as a tether map file: " + e.getDetailMsg());
  } catch (const OutputError& e) {
    throw OutputError("cannot read " + path + " as a tether map file: " + e.what());
  }
  return m;
}

}  // namespace tether::sweep

#include "checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "grid.hpp"

namespace tether::sweep {

static_assert(std::endian::native == std::endian::little, "the checkpoint format is little-endian");

namespace {

constexpr std::uint32_t record_magic = 0x54505452u;
constexpr std::size_t frame_overhead = 4 + 4 + 8;
constexpr const char* header_magic = "tether bifurcation checkpoint 2\n";

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    out_.append(p, sizeof v);
  }
  void put(const std::vector<double>& v) {
    put(static_cast<std::uint32_t>(v.size()));
    // An empty vector's data() may be null, and memcpy from null is undefined even for 0 bytes
    // (a failed grid point has no final state).
    if (!v.empty()) out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  }
  void put(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size()));
    out_.append(s);
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const char* data, std::size_t size) : p_(data), end_(data + size) {}
  template <class T>
  void get(T& v) {
    need(sizeof v);
    std::memcpy(&v, p_, sizeof v);
    p_ += sizeof v;
  }
  void get(std::vector<double>& v) {
    std::uint32_t n = 0;
    get(n);
    need(std::size_t{n} * sizeof(double));
    v.resize(n);
    if (n > 0) std::memcpy(v.data(), p_, std::size_t{n} * sizeof(double));
    p_ += std::size_t{n} * sizeof(double);
  }
  void get(std::string& s) {
    std::uint32_t n = 0;
    get(n);
    need(n);
    s.assign(p_, n);
    p_ += n;
  }
  bool done() const { return p_ == end_; }

 private:
  void need(std::size_t n) {
    if (static_cast<std::size_t>(end_ - p_) < n) throw CheckpointError("payload too short");
  }
  const char* p_;
  const char* end_;
};

std::string encode_payload(const PointRecord& r) {
  Writer w;
  w.put(r.index);
  w.put(r.status);
  w.put(r.parameter);
  w.put(r.recorded);
  w.put(r.time);
  w.put(r.pitch);
  w.put(r.pitch_rate);
  w.put(r.lyapunov);
  w.put(r.orbital_period);
  w.put(r.final_state);
  w.put(r.message);
  for (const std::int64_t count : {r.work.rhs_calls, r.work.accepted_steps, r.work.rejected_steps,
                                   r.work.jacobian_evaluations, r.work.factorisations})
    w.put(count);
  return std::move(w.bytes());
}

PointRecord decode_payload(const char* data, std::size_t size) {
  Reader in(data, size);
  PointRecord r;
  in.get(r.index);
  in.get(r.status);
  in.get(r.parameter);
  in.get(r.recorded);
  in.get(r.time);
  in.get(r.pitch);
  in.get(r.pitch_rate);
  in.get(r.lyapunov);
  in.get(r.orbital_period);
  in.get(r.final_state);
  in.get(r.message);
  for (std::int64_t* count : {&r.work.rhs_calls, &r.work.accepted_steps, &r.work.rejected_steps,
                              &r.work.jacobian_evaluations, &r.work.factorisations})
    in.get(*count);
  if (!in.done()) throw CheckpointError("payload has trailing bytes");
  return r;
}

}  // namespace

std::string CheckpointHeader::text() const {
  return std::string(header_magic) + "case_hash " + hex(case_hash) + "\npoints " + std::to_string(points) +
         "\nsamples " + std::to_string(samples) + "\n\n";
}

std::string encode_record(const PointRecord& r) {
  const std::string payload = encode_payload(r);
  Writer w;
  w.put(record_magic);
  w.put(static_cast<std::uint32_t>(payload.size()));
  w.bytes() += payload;
  w.put(fnv1a(payload.data(), payload.size()));
  return std::move(w.bytes());
}

std::vector<PointRecord> decode_records(const std::string& bytes, std::size_t& offset, bool& truncated,
                                        const std::string& where) {
  std::vector<PointRecord> records;
  truncated = false;
  while (offset < bytes.size()) {
    const std::size_t left = bytes.size() - offset;
    const char* p = bytes.data() + offset;
    const auto corrupt = [&](const std::string& why) {
      return CheckpointError(where + " is corrupt: record " + std::to_string(records.size() + 1) +
                             " at byte " + std::to_string(offset) + " " + why +
                             ". Delete the file to start the sweep over, or restore a good copy.");
    };
    std::uint32_t magic = 0, length = 0;
    if (left < 8) {
      if (left >= 4 && (std::memcpy(&magic, p, 4), magic != record_magic)) throw corrupt("has a bad marker");
      truncated = true;
      return records;
    }
    std::memcpy(&magic, p, 4);
    std::memcpy(&length, p + 4, 4);
    if (magic != record_magic) throw corrupt("has a bad marker");
    if (left < frame_overhead + length) {
      truncated = true;
      return records;
    }
    std::uint64_t checksum = 0;
    std::memcpy(&checksum, p + 8 + length, 8);
    if (checksum != fnv1a(p + 8, length)) throw corrupt("fails its checksum");
    try {
      records.push_back(decode_payload(p + 8, length));
    } catch (const CheckpointError& e) {
      throw corrupt(std::string("does not decode (") + e.what() + ")");
    }
    offset += frame_overhead + length;
  }
  return records;
}

CheckpointContents read_checkpoint(const std::string& path, const CheckpointHeader& expected) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("cannot read checkpoint " + path);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string bytes = buffer.str();
  const std::string header = expected.text();
  CheckpointContents contents;
  const std::size_t header_end = bytes.find("\n\n");
  if (bytes.compare(0, std::strlen(header_magic), header_magic) != 0 || header_end == std::string::npos) {
    if (bytes.size() < header.size() && header.compare(0, bytes.size(), bytes) == 0) {
      // cut short while its header was being written: nothing in it yet
      contents.warnings.push_back("checkpoint " + path + " has an incomplete header and no records; ignoring it");
      return contents;
    }
    throw CheckpointError(path + " is not a tether bifurcation checkpoint (bad header); delete it to start over");
  }
  if (bytes.compare(0, header.size(), header) != 0) {
    const auto one_line = [](std::string s) {
      for (char& ch : s)
        if (ch == '\n') ch = ',';
      return s;
    };
    throw CheckpointError("checkpoint " + path + " belongs to a different case or grid (it has " +
                          one_line(bytes.substr(std::strlen(header_magic), header_end - std::strlen(header_magic))) +
                          "; this run needs " +
                          one_line(header.substr(std::strlen(header_magic), header.size() - std::strlen(header_magic) - 2)) +
                          "): run with the case it was made for, or delete it (or use --force without --resume) "
                          "to start over");
  }
  std::size_t offset = header.size();
  bool truncated = false;
  contents.records = decode_records(bytes, offset, truncated, "checkpoint " + path);
  contents.valid_bytes = offset;
  if (truncated) {
    contents.warnings.push_back("checkpoint " + path + ": discarding an incomplete last record (" +
                                std::to_string(bytes.size() - offset) +
                                " bytes, cut short by a kill); its point will be computed again");
  }
  for (const PointRecord& r : contents.records) {
    if (r.index < 0 || r.index >= expected.points || static_cast<std::int64_t>(r.pitch.size()) != expected.samples ||
        r.pitch_rate.size() != r.pitch.size() || r.time.size() != r.pitch.size()) {
      throw CheckpointError("checkpoint " + path + " is corrupt: a record for point " + std::to_string(r.index) +
                            " does not fit the grid; delete the file to start over");
    }
  }
  return contents;
}

std::string checkpoint_path(const std::string& output, int rank) {
  return output + ".checkpoint" + (rank > 0 ? "." + std::to_string(rank) : std::string());
}

std::vector<std::string> checkpoint_files(const std::string& output) {
  std::vector<std::string> files;
  if (std::filesystem::exists(checkpoint_path(output, 0))) files.push_back(checkpoint_path(output, 0));
  for (const auto& [file, rank] : numbered_siblings(output, ".checkpoint."))
    files.push_back(checkpoint_path(output, static_cast<int>(rank)));
  std::sort(files.begin(), files.end());
  return files;
}

namespace {
void write_all(int fd, const std::string& bytes, const std::string& path) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw WriteError("cannot write checkpoint " + path + ": " + std::strerror(errno));  // e.g. a full disk
    }
    done += static_cast<std::size_t>(n);
  }
}
}  // namespace

CheckpointWriter::CheckpointWriter(const std::string& path, const CheckpointHeader& header, std::size_t keep_bytes)
    : path_(path) {
  if (keep_bytes > 0) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0 || ::ftruncate(fd_, static_cast<off_t>(keep_bytes)) != 0 || ::lseek(fd_, 0, SEEK_END) < 0)
      throw WriteError("cannot reopen checkpoint " + path + ": " + std::strerror(errno));
  } else {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) throw WriteError("cannot create checkpoint " + path + ": " + std::strerror(errno));
    try {
      write_all(fd_, header.text(), path_);
    } catch (...) {  // nothing in it yet: leave nothing behind
      ::close(fd_);
      ::unlink(path.c_str());
      throw;
    }
  }
}

CheckpointWriter::~CheckpointWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void CheckpointWriter::append(const PointRecord& r) { write_all(fd_, encode_record(r), path_); }

void CheckpointWriter::sync() {
  if (fd_ >= 0) ::fsync(fd_);
}

}  // namespace tether::sweep

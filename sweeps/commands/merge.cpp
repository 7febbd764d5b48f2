// `tether merge [-o] OUT.h5 SHARD.h5 ...`: joins the shard files of one sweep (--shard K/N) into
// the file the unsharded run would have written (same datasets, bit for bit).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>

#include "../sweep/bifurcation_file.hpp"
#include "../sweep/grid.hpp"
#include "commands.hpp"

namespace tether::commands {

namespace {

sweep::Shard shard_of(const std::string& path, const std::string& text) {
  try {
    return sweep::parse_shard(text);
  } catch (const std::invalid_argument&) {
    throw OutputError(path + " has a bad shard attribute '" + text + "'");
  }
}

}  // namespace

int merge(int argc, const char* const* argv) {
  std::vector<std::string> files;
  std::string output;  // from -o; else the first file
  bool force = false, quiet = false;
  std::string text;
  for (int i = 0; i < argc; ++i) text += (i ? " " : "") + std::string(argv[i]);
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << "tether merge -o OUT.h5 SHARD1.h5 SHARD2.h5 ... [--force] [--quiet]\n"
                   "tether merge OUT.h5 SHARD1.h5 SHARD2.h5 ... [--force] [--quiet]\n"
                   "  Joins the files of `tether bifurcation --shard K/N` (all K of one N, same case and grid)\n"
                   "  into OUT.h5, identical in its datasets to the unsharded sweep.\n";
      return 0;
    }
    const bool takes_output = a == "-o" || a == "--output";
    if (takes_output || a.rfind("--output=", 0) == 0 || (a.rfind("-o", 0) == 0 && a.size() > 2)) {
      if (!output.empty()) throw cli::UsageError("the output is given twice (tether merge --help)");
      if (takes_output && i + 1 >= argc) throw cli::UsageError(a + " needs a file name (tether merge --help)");
      output = takes_output ? argv[++i] : a.substr(a[1] == 'o' ? 2 : std::strlen("--output="));
      if (output.empty()) throw cli::UsageError(a + " needs a file name (tether merge --help)");
    } else if (a == "--force") force = true;
    else if (a == "--quiet" || a == "-q") quiet = true;
    else if (a.rfind("-", 0) == 0) throw cli::UsageError("unknown option '" + a + "' (tether merge --help)");
    else files.push_back(a);
  }
  if (output.empty() && !files.empty()) {
    output = files.front();
    files.erase(files.begin());
  }
  if (output.empty() || files.empty())
    throw cli::UsageError("expected -o OUT.h5 (or OUT.h5 first) and at least one shard file (tether merge --help)");
  for (const std::string& f : files) {
    if (!std::filesystem::exists(f)) throw OutputError("shard file " + f + " does not exist");
    if (std::filesystem::exists(output) && std::filesystem::equivalent(f, output))
      throw cli::UsageError("the output " + output + " is also given as a shard");
  }
  check_output_path(output, force);

  std::vector<sweep::BifurcationFile> shards;
  for (const std::string& f : files) shards.push_back(sweep::read_bifurcation(f));
  const sweep::BifurcationFile& first = shards.front();
  const sweep::Shard first_shard = shard_of(files.front(), first.meta.shard);
  std::map<int, std::string> seen;  // shard index -> file
  std::map<std::int64_t, std::pair<sweep::PointRecord, std::string>> points;
  for (std::size_t s = 0; s < shards.size(); ++s) {
    const sweep::BifurcationFile& b = shards[s];
    const sweep::SweepMeta& m = b.meta;
    const auto differ = [&](const std::string& what, const std::string& mine, const std::string& theirs) {
      return OutputError(files[s] + " is from a different case or grid than " + files.front() + " (" + what + " " +
                         mine + " vs " + theirs + "); only shards of one sweep can be merged");
    };
    if (m.case_hash != first.meta.case_hash) throw differ("case_hash", sweep::hex(m.case_hash), sweep::hex(first.meta.case_hash));
    if (m.parameter != first.meta.parameter) throw differ("parameter", m.parameter, first.meta.parameter);
    if (m.points != first.meta.points || m.samples != first.meta.samples)
      throw differ("points x samples", std::to_string(m.points) + "x" + std::to_string(m.samples),
                   std::to_string(first.meta.points) + "x" + std::to_string(first.meta.samples));
    if (m.lyapunov != first.meta.lyapunov || b.model != first.model || m.seeding != first.meta.seeding)
      throw differ("model/seeding/lyapunov", b.model + "/" + m.seeding, first.model + "/" + first.meta.seeding);
    const sweep::Shard shard = shard_of(files[s], m.shard);
    if (shard.count != first_shard.count)
      throw OutputError(files[s] + " is shard " + m.shard + " but " + files.front() + " is shard " + first.meta.shard +
                        ": shards of different splits cannot be merged");
    if (!seen.emplace(shard.index, files[s]).second)
      throw OutputError("shard " + m.shard + " is given twice: " + seen[shard.index] + " and " + files[s]);
    for (const sweep::PointRecord& r : b.records) {
      const auto [it, inserted] = points.emplace(r.index, std::make_pair(r, files[s]));
      if (!inserted)
        throw OutputError("grid point " + std::to_string(r.index) + " is in both " + it->second.second + " and " +
                          files[s]);
    }
  }
  std::string missing;
  for (int k = 1; k <= first_shard.count; ++k)
    if (!seen.count(k)) missing += (missing.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(first_shard.count);
  if (!missing.empty()) throw OutputError("cannot merge: shard(s) " + missing + " missing");
  if (static_cast<std::int64_t>(points.size()) != first.meta.points ||
      (!points.empty() && (points.begin()->first != 0 || points.rbegin()->first != first.meta.points - 1)))
    throw OutputError("cannot merge: the shards hold " + std::to_string(points.size()) + " of " +
                      std::to_string(first.meta.points) + " grid points");

  std::vector<sweep::PointRecord> records;
  for (auto& [index, entry] : points) records.push_back(std::move(entry.first));
  sweep::SweepMeta meta = first.meta;
  meta.shard = "1/1";
  {
    ResultFile out(output, force);
    out.write_provenance({text, first.model});
    sweep::copy_parameters(files.front(), out);
    sweep::write_bifurcation(out, meta, records);
    out.commit();
  }
  if (!quiet)
    std::printf("tether merge: %zu shards, %zu points of %s -> %s\n", files.size(), records.size(),
                meta.parameter.c_str(), output.c_str());
  return 0;
}

}  // namespace tether::commands

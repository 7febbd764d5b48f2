// Sweep driver pieces in-process: the grid, work units, shards, and the checkpoint codec.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <unistd.h>

#include "sweep/checkpoint.hpp"
#include "sweep/grid.hpp"

using namespace tether;
using namespace tether::sweep;
using Catch::Matchers::Contains;

namespace {
std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("tether-units-" + std::to_string(::getpid()) + "-" + name)).string();
}
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}  // namespace

TEST_CASE("a linear grid includes both ends exactly and an explicit list replaces it", "[sweeps][grid]") {
  Case c;
  c.analysis.from = 0.0;
  c.analysis.to = 0.4;
  c.analysis.count = 300;
  const Grid g = make_grid(c);
  REQUIRE(g.size() == 300);
  CHECK(g.value(0) == 0.0);
  CHECK(g.value(299) == 0.4);
  for (std::size_t i = 1; i < g.size(); ++i) CHECK(g.value(i) > g.value(i - 1));
  CHECK(coordinate_name(g.parameter) == "orbit_eccentricity");

  set_case_value(c, "analysis.values", "0.3, 0.1,0.2");
  const Grid listed = make_grid(c);
  CHECK(listed.listed == std::vector<double>{0.3, 0.1, 0.2});
  CHECK(listed.size() == 3);
  CHECK(point_case(c, listed, 1).orbit.eccentricity == 0.1);
}

TEST_CASE("grid values outside the swept key's range are refused, naming key, value and range", "[sweeps][grid]") {
  Case c;
  c.analysis.from = 0.5;
  c.analysis.to = 1.0;  // e = 1 is not an ellipse
  c.analysis.count = 3;
  CHECK_THROWS_WITH(make_grid(c), Contains("orbit.eccentricity = 1 is not allowed") && Contains("[0, 1)") &&
                                      Contains("grid point 2"));
  CHECK_THROWS_WITH(set_case_value(c, "analysis.values", "0.1,x"), Contains("analysis.values = 0.1,x is not allowed"));
}

TEST_CASE("work units are single points when fixed and chains when continuing, dealt round-robin", "[sweeps][grid]") {
  Case c;
  CHECK(work_units(c, 5).size() == 5);
  c.analysis.seeding = "continuation";
  const Units whole = work_units(c, 5);
  REQUIRE(whole.size() == 1);
  CHECK(whole[0].count == 5);
  c.analysis.continuation_block = 2;
  const Units chains = work_units(c, 5);
  REQUIRE(chains.size() == 3);
  CHECK(chains[2].first == 4);
  CHECK(chains[2].count == 1);
  const Units second = chains.deal(1, 2);
  REQUIRE(second.size() == 1);
  CHECK(second[0].first == 2);
  // Dealing twice (a shard, then MPI ranks) is dealing once to the product of the parts.
  const Units shard = work_units(Case{}, 10).deal(1, 3);  // units 1, 4, 7
  REQUIRE(shard.size() == 3);
  CHECK(shard.deal(1, 2)[0].first == 4);
  CHECK(shard.deal(0, 2).size() == 2);
  CHECK(work_units(Case{}, 2).deal(2, 3).size() == 0);
  CHECK(parse_shard("3/4").index == 3);
  CHECK_THROWS_WITH(parse_shard("0/4"), Contains("1 <= K <= N"));
  CHECK_THROWS_WITH(parse_shard("5/4"), Contains("--shard 5/4 is not allowed"));
  CHECK_THROWS(parse_shard("2"));
}

TEST_CASE("a grid near the largest analysis.count holds no per-point storage", "[sweeps][grid]") {
  // The grid and its units are computed on demand: making them for 1e7 points allocates
  // nothing per point (and validates the two end points, not 1e7 cases), so a shard of one
  // point of such a grid starts at once (tests/sweeps/test_sweeps_cli.cpp runs one).
  Case c;
  c.analysis.to = 0.5;
  c.analysis.count = 10000000;
  const Grid g = make_grid(c);
  CHECK(g.size() == 10000000);
  CHECK(g.listed.empty());
  CHECK(g.value(9999999) == 0.5);
  CHECK(g.value(5000000) == 0.5 * 5000000 / 9999999);
  const Units units = work_units(c, g.size());
  CHECK(units.size() == 10000000);
  CHECK(sizeof(units) <= 6 * sizeof(std::size_t));
  const Units one = units.deal(9999999 - 1, 9999999);  // shard 9999999/9999999: units 9999998, and no more
  REQUIRE(one.size() == 1);
  CHECK(one[0].first == 9999998);
  c.analysis.to = 1.0;  // the last point, e = 1, is checked without building the others
  CHECK_THROWS_WITH(make_grid(c), Contains("grid point 9999999"));
}

TEST_CASE("the case hash tells cases and grids apart", "[sweeps][grid]") {
  Case a;
  a.analysis.count = 4;
  Case b = a;
  CHECK(case_hash(a, make_grid(a)) == case_hash(b, make_grid(b)));
  b.tether.damping = 0.06;
  CHECK(case_hash(a, make_grid(a)) != case_hash(b, make_grid(b)));
  Case d = a;
  d.analysis.to = 0.41;
  CHECK(case_hash(a, make_grid(a)) != case_hash(d, make_grid(d)));
}

namespace {
PointRecord sample_record(std::int64_t index) {
  PointRecord r;
  r.index = index;
  r.status = index % 2;
  r.parameter = 0.1 * static_cast<double>(index);
  r.recorded = 2;
  r.time = {1.0, 2.0, std::numeric_limits<double>::quiet_NaN()};
  r.pitch = {0.1, -0.2, std::numeric_limits<double>::quiet_NaN()};
  r.pitch_rate = {1e-5, std::nextafter(1e-5, 1.0), std::numeric_limits<double>::quiet_NaN()};
  r.lyapunov = 1.0 / 3.0;
  r.orbital_period = 5490.0;
  r.final_state = {1.0, 2.0, 3.0, 4.0, 5.0};
  r.message = index % 2 ? "integration stopped" : "";
  return r;
}
}  // namespace

TEST_CASE("checkpoint records round-trip bit for bit and truncation or corruption is detected", "[sweeps][checkpoint]") {
  std::string bytes = encode_record(sample_record(3)) + encode_record(sample_record(4));
  std::size_t offset = 0;
  bool truncated = true;
  std::vector<PointRecord> back = decode_records(bytes, offset, truncated, "test");
  REQUIRE(back.size() == 2);
  CHECK_FALSE(truncated);
  CHECK(offset == bytes.size());
  const PointRecord expected = sample_record(3);
  CHECK(back[0].index == 3);
  CHECK(back[0].message == "integration stopped");  // odd index
  CHECK(back[1].message == "");
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(same_bits(back[0].time[k], expected.time[k]));
    CHECK(same_bits(back[0].pitch_rate[k], expected.pitch_rate[k]));
  }
  CHECK(back[0].final_state == expected.final_state);

  const std::string cut = bytes.substr(0, bytes.size() - 5);  // a kill during the second write
  offset = 0;
  back = decode_records(cut, offset, truncated, "test");
  CHECK(back.size() == 1);
  CHECK(truncated);
  CHECK(offset == encode_record(sample_record(3)).size());

  std::string flipped = bytes;
  flipped[bytes.size() / 4] ^= 0x10;  // inside the first payload
  offset = 0;
  CHECK_THROWS_WITH(decode_records(flipped, offset, truncated, "test"), Contains("corrupt") && Contains("checksum"));
}

// A failed point has no final state (and a point without samples no series): encoding and
// decoding empty vectors must not memcpy from their null data() (UBSan under the asan preset).
TEST_CASE("a failed point with an empty final state round-trips through the checkpoint", "[sweeps][checkpoint]") {
  PointRecord failed = sample_record(5);
  failed.status = 1;
  failed.final_state.clear();
  failed.final_state.shrink_to_fit();
  REQUIRE(failed.final_state.data() == nullptr);
  const std::string bytes = encode_record(failed);
  std::size_t offset = 0;
  bool truncated = true;
  const std::vector<PointRecord> back = decode_records(bytes, offset, truncated, "test");
  REQUIRE(back.size() == 1);
  CHECK(back[0].final_state.empty());
  CHECK(back[0].status == 1);
  CHECK(back[0].message == failed.message);
}

TEST_CASE("a checkpoint file is checked against the case and grid in its header", "[sweeps][checkpoint]") {
  const std::string path = temp_path("units.checkpoint");
  const CheckpointHeader header{0x1234u, 10, 3};
  {
    CheckpointWriter w(path, header, 0);
    w.append(sample_record(0));
    w.append(sample_record(7));
  }
  CheckpointContents c = read_checkpoint(path, header);
  CHECK(c.records.size() == 2);
  CHECK(c.warnings.empty());
  CheckpointHeader other = header;
  other.case_hash = 0x1235u;
  CHECK_THROWS_WITH(read_checkpoint(path, other), Contains("belongs to a different case or grid"));
  other = header;
  other.points = 5;  // record 7 would not fit; the header already differs
  CHECK_THROWS_WITH(read_checkpoint(path, other), Contains("different case or grid"));
  // Reopen at the last whole record after a partial write, then append.
  { std::ofstream(path, std::ios::app | std::ios::binary) << "RTPT\x40"; }
  c = read_checkpoint(path, header);
  CHECK(c.records.size() == 2);
  REQUIRE(c.warnings.size() == 1);
  CHECK_THAT(c.warnings[0], Contains("incomplete last record"));
  {
    CheckpointWriter w(path, header, c.valid_bytes);
    w.append(sample_record(9));
  }
  c = read_checkpoint(path, header);
  CHECK(c.records.size() == 3);
  CHECK(c.warnings.empty());
  std::filesystem::remove(path);
}

// MCAP writer/reader and CDR messages: exact CDR bytes for alignment, a round trip of every message
// type through a file, a log cut at every byte offset reads back exactly the complete records before
// the cut, the summary and footer exist after close(), and bad files are errors rather than crashes.
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <lz4frame.h>
#include <zstd.h>

#include "cellmate/io/cdr.hpp"
#include "cellmate/io/mcap_compression.hpp"
#include "cellmate/io/mcap_reader.hpp"
#include "cellmate/io/mcap_writer.hpp"

namespace cellmate::io {
namespace {

// Per process: ctest runs the cases of this file in parallel, each its own process.
std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("cellmate_test_mcap_" + std::to_string(::getpid()) + "_" + name + ".mcap"))
      .string();
}

std::vector<uint8_t> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

msg::Header header(int32_t sec, const std::string& frame) { return {{sec, 250'000'000U}, frame}; }

msg::JointState joint_state(int i) {
  msg::JointState m;
  m.header = header(i, "base");
  for (int k = 0; k < 7; ++k) {
    m.name.push_back("joint" + std::to_string(k + 1));
    m.position.push_back(0.1 * k + i);
    m.velocity.push_back(-0.01 * k);
    m.effort.push_back(1.5 * k);
  }
  return m;
}

msg::TransformStamped transform(const std::string& child) {
  msg::TransformStamped t;
  t.header = header(3, "world");
  t.child_frame_id = child;
  t.transform.translation = {1, 2, 3};
  t.transform.rotation = {0, 0, 0.7071067811865476, 0.7071067811865476};
  return t;
}

// --- CDR -----------------------------------------------------------------------------------------------

TEST(Cdr, MetricBytesFollowAlignmentRules) {
  msg::Metric m{{1, 2}, "a", 1.5, ""};
  const std::vector<uint8_t> got = serialize(m);
  std::vector<uint8_t> want = {0x00, 0x01, 0x00, 0x00,          // encapsulation CDR_LE
                               1,    0,    0,    0,             // sec
                               2,    0,    0,    0,             // nanosec
                               2,    0,    0,    0,    'a', 0,  // "a": length 2 incl. NUL
                               0,    0};                        // pad to 8 (offset 14 -> 16)
  const double v = 1.5;
  const auto* vb = reinterpret_cast<const uint8_t*>(&v);
  want.insert(want.end(), vb, vb + 8);
  want.insert(want.end(), {1, 0, 0, 0, 0});  // "": length 1, NUL
  EXPECT_EQ(got, want);
}

TEST(Cdr, SchemaTextHasDependenciesWithSeparators) {
  const Ros2Schema& s = schema_of<msg::JointState>();
  EXPECT_EQ(s.name, "sensor_msgs/msg/JointState");
  const std::string sep = std::string(80, '=') + "\nMSG: ";
  EXPECT_EQ(s.text.find("std_msgs/Header header\n"), 0U);
  EXPECT_NE(s.text.find(sep + "std_msgs/Header\n"), std::string::npos);
  EXPECT_NE(s.text.find(sep + "builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"), std::string::npos);
  const Ros2Schema& tf = schema_of<msg::TFMessage>();
  EXPECT_EQ(tf.name, "tf2_msgs/msg/TFMessage");
  for (const char* dep : {"geometry_msgs/TransformStamped", "geometry_msgs/Transform", "geometry_msgs/Vector3",
                          "geometry_msgs/Quaternion", "std_msgs/Header", "builtin_interfaces/Time"}) {
    EXPECT_NE(tf.text.find(sep + dep + "\n"), std::string::npos) << dep;
  }
  EXPECT_EQ(schema_of<msg::Metric>().name, "cellmate_msgs/msg/Metric");
}

TEST(Cdr, TruncatedOrForeignBytesAreErrorsNotCrashes) {
  const std::vector<uint8_t> full = serialize(joint_state(1));
  ASSERT_TRUE(deserialize<msg::JointState>(full).ok());
  for (std::size_t n = 0; n < full.size(); ++n) {
    EXPECT_FALSE(deserialize<msg::JointState>(std::span(full).first(n)).ok()) << n;
  }
  std::vector<uint8_t> be = full;
  be[1] = 0x00;  // CDR_BE
  EXPECT_FALSE(deserialize<msg::JointState>(be).ok());
  std::vector<uint8_t> huge = {0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xFF, 0xFF, 0xFF, 0x7F};
  EXPECT_FALSE(deserialize<msg::JointState>(huge).ok());  // a 2^31-byte frame_id: no allocation, an error
}

TEST(Cdr, TimeFromNanoseconds) {
  EXPECT_EQ(msg::Time::from_ns(1'500'000'000).sec, 1);
  EXPECT_EQ(msg::Time::from_ns(1'500'000'000).nanosec, 500'000'000U);
  EXPECT_EQ(msg::Time::from_ns(-1).sec, -1);
  EXPECT_EQ(msg::Time::from_ns(-1).nanosec, 999'999'999U);
  EXPECT_EQ(msg::Time::from_ns(-1).to_ns(), -1);
}

// --- MCAP round trip -----------------------------------------------------------------------------------

template <typename T>
uint16_t channel_for(McapWriter& w, const std::string& topic) {
  const Ros2Schema& s = schema_of<T>();
  const uint16_t sid = w.add_schema(s.name, "ros2msg", s.text);
  EXPECT_NE(sid, 0);
  return w.add_channel(topic, sid, "cdr", {{"offered_qos_profiles", ""}});
}

template <typename T>
T read_back(const McapReader& r, const std::string& topic) {
  for (const McapMessage& m : r.messages()) {
    if (r.channel(m.channel_id)->topic == topic) {
      Result<T> v = deserialize<T>(m.data);
      EXPECT_TRUE(v.ok()) << topic << ": " << (v ? "" : v.error().message);
      return v ? *v : T{};
    }
  }
  ADD_FAILURE() << "no message on " << topic;
  return T{};
}

TEST(Mcap, RoundTripOfEveryMessageType) {
  const std::string path = temp_path("roundtrip");
  msg::JointState js = joint_state(4);
  msg::WrenchStamped ws{header(5, "tool0"), {{1, -2, 3.25}, {0.1, 0.2, -0.3}}};
  msg::PoseStamped ps{header(6, "world"), {{0.5, 0.25, 1}, {0, 0.6, 0, 0.8}}};
  msg::TransformStamped ts = transform("tool0");
  msg::TFMessage tf{{transform("a"), transform("bb"), transform("ccc")}};
  msg::Image img{header(7, "camera"), 2, 3, "rgb8", 0, 9, {}};
  for (int k = 0; k < 18; ++k) img.data.push_back(static_cast<uint8_t>(k * 13));
  msg::OccupancyGrid grid;
  grid.header = header(8, "map");
  grid.info = {{8, 1}, 0.05F, 3, 2, {{-1, -2, 0}, {0, 0, 0, 1}}};
  grid.data = {0, 100, -1, 50, 0, 0};
  msg::String str{"hello, cell"};
  msg::TaskState task{{9, 0}, "grasp", "approach"};
  msg::SafetyEvent ev{{10, 5}, "protective_stop", "person in zone A"};
  msg::Metric met{{11, 7}, "cycle_time", 12.5, "s"};
  msg::Header hdr = header(12, "h");
  msg::Time tm{13, 14};
  {
    Result<McapWriter> w = McapWriter::open(path);
    ASSERT_TRUE(w.ok()) << w.error().message;
    auto put = [&](uint16_t ch, const std::vector<uint8_t>& d, uint64_t t) {
      ASSERT_TRUE(w->write(ch, static_cast<uint32_t>(t), t, t + 1, d).ok());
    };
    put(channel_for<msg::JointState>(*w, "/joint_states"), serialize(js), 100);
    put(channel_for<msg::WrenchStamped>(*w, "/wrench"), serialize(ws), 200);
    put(channel_for<msg::PoseStamped>(*w, "/pose"), serialize(ps), 300);
    put(channel_for<msg::TransformStamped>(*w, "/ts"), serialize(ts), 400);
    put(channel_for<msg::TFMessage>(*w, "/tf"), serialize(tf), 500);
    put(channel_for<msg::Image>(*w, "/image"), serialize(img), 600);
    put(channel_for<msg::OccupancyGrid>(*w, "/map"), serialize(grid), 700);
    put(channel_for<msg::String>(*w, "/log"), serialize(str), 800);
    put(channel_for<msg::TaskState>(*w, "/task"), serialize(task), 900);
    put(channel_for<msg::SafetyEvent>(*w, "/safety"), serialize(ev), 1000);
    put(channel_for<msg::Metric>(*w, "/metric"), serialize(met), 1100);
    put(channel_for<msg::Header>(*w, "/header"), serialize(hdr), 1200);
    put(channel_for<msg::Time>(*w, "/time"), serialize(tm), 1300);
    ASSERT_TRUE(w->close().ok());
  }
  Result<McapReader> r = McapReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->truncated()) << r->truncation();
  EXPECT_EQ(r->profile(), "ros2");
  EXPECT_EQ(r->library(), "cellmate");
  EXPECT_EQ(r->schemas().size(), 13U);
  EXPECT_EQ(r->channels().size(), 13U);
  ASSERT_EQ(r->messages().size(), 13U);
  EXPECT_EQ(r->messages()[2].log_time_ns, 300U);
  EXPECT_EQ(r->messages()[2].publish_time_ns, 301U);
  EXPECT_EQ(r->messages()[2].sequence, 300U);
  EXPECT_EQ(r->channels()[0].metadata.at("offered_qos_profiles"), "");
  EXPECT_EQ(r->schema(r->channels()[0].schema_id)->data.size(), schema_of<msg::JointState>().text.size());

  const auto js2 = read_back<msg::JointState>(*r, "/joint_states");
  EXPECT_EQ(js2.header.frame_id, "base");
  EXPECT_EQ(js2.header.stamp.sec, 4);
  EXPECT_EQ(js2.header.stamp.nanosec, 250'000'000U);
  EXPECT_EQ(js2.name, js.name);
  EXPECT_EQ(js2.position, js.position);
  EXPECT_EQ(js2.velocity, js.velocity);
  EXPECT_EQ(js2.effort, js.effort);
  const auto ws2 = read_back<msg::WrenchStamped>(*r, "/wrench");
  EXPECT_EQ(ws2.wrench.force.z, 3.25);
  EXPECT_EQ(ws2.wrench.torque.z, -0.3);
  const auto ps2 = read_back<msg::PoseStamped>(*r, "/pose");
  EXPECT_EQ(ps2.pose.position.y, 0.25);
  EXPECT_EQ(ps2.pose.orientation.w, 0.8);
  const auto ts2 = read_back<msg::TransformStamped>(*r, "/ts");
  EXPECT_EQ(ts2.child_frame_id, "tool0");
  EXPECT_EQ(ts2.transform.translation.z, 3);
  EXPECT_EQ(ts2.transform.rotation.w, ts.transform.rotation.w);
  const auto tf2 = read_back<msg::TFMessage>(*r, "/tf");
  ASSERT_EQ(tf2.transforms.size(), 3U);
  EXPECT_EQ(tf2.transforms[2].child_frame_id, "ccc");
  EXPECT_EQ(tf2.transforms[1].transform.rotation.z, ts.transform.rotation.z);
  const auto img2 = read_back<msg::Image>(*r, "/image");
  EXPECT_EQ(img2.height, 2U);
  EXPECT_EQ(img2.width, 3U);
  EXPECT_EQ(img2.encoding, "rgb8");
  EXPECT_EQ(img2.step, 9U);
  EXPECT_EQ(img2.data, img.data);
  const auto grid2 = read_back<msg::OccupancyGrid>(*r, "/map");
  EXPECT_EQ(grid2.info.resolution, 0.05F);
  EXPECT_EQ(grid2.info.width, 3U);
  EXPECT_EQ(grid2.info.map_load_time.sec, 8);
  EXPECT_EQ(grid2.info.origin.position.y, -2);
  EXPECT_EQ(grid2.data, grid.data);
  EXPECT_EQ(read_back<msg::String>(*r, "/log").data, "hello, cell");
  const auto task2 = read_back<msg::TaskState>(*r, "/task");
  EXPECT_EQ(task2.state, "grasp");
  EXPECT_EQ(task2.previous, "approach");
  const auto ev2 = read_back<msg::SafetyEvent>(*r, "/safety");
  EXPECT_EQ(ev2.kind, "protective_stop");
  EXPECT_EQ(ev2.text, "person in zone A");
  EXPECT_EQ(ev2.stamp.nanosec, 5U);
  const auto met2 = read_back<msg::Metric>(*r, "/metric");
  EXPECT_EQ(met2.name, "cycle_time");
  EXPECT_EQ(met2.value, 12.5);
  EXPECT_EQ(met2.unit, "s");
  EXPECT_EQ(read_back<msg::Header>(*r, "/header").frame_id, "h");
  EXPECT_EQ(read_back<msg::Time>(*r, "/time").nanosec, 14U);
  std::remove(path.c_str());
}

TEST(Mcap, SummaryAndFooterArePresentAfterClose) {
  const std::string path = temp_path("summary");
  {
    Result<McapWriter> w = McapWriter::open(path);
    ASSERT_TRUE(w.ok());
    const uint16_t a = channel_for<msg::JointState>(*w, "/a");
    const uint16_t b = channel_for<msg::Metric>(*w, "/b");
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(w->write(a, i, 1000 + i, 1000 + i, serialize(joint_state(i))).ok());
    ASSERT_TRUE(w->write(b, 0, 500, 500, serialize(msg::Metric{{0, 500}, "x", 1, "m"})).ok());
    ASSERT_TRUE(w->close().ok());
    ASSERT_TRUE(w->close().ok());  // idempotent
    EXPECT_FALSE(w->write(a, 9, 9, 9, {}).ok());
  }
  const std::vector<uint8_t> bytes = slurp(path);
  ASSERT_GT(bytes.size(), 16U);
  const std::vector<uint8_t> magic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
  EXPECT_TRUE(std::equal(magic.begin(), magic.end(), bytes.end() - 8));
  EXPECT_EQ(bytes[bytes.size() - 8 - 29], 0x02);  // Footer opcode: 1 + 8 + 20 bytes before the magic
  Result<McapReader> r = McapReader::parse(bytes);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->has_data_end());
  EXPECT_TRUE(r->has_footer());
  EXPECT_FALSE(r->truncated());
  EXPECT_GT(r->summary_start(), 0U);
  ASSERT_TRUE(r->statistics().has_value());
  EXPECT_EQ(r->statistics()->message_count, 6U);
  EXPECT_EQ(r->statistics()->schema_count, 2U);
  EXPECT_EQ(r->statistics()->channel_count, 2U);
  EXPECT_EQ(r->statistics()->message_start_time, 500U);
  EXPECT_EQ(r->statistics()->message_end_time, 1004U);
  EXPECT_EQ(r->statistics()->channel_message_counts.at(0), 5U);
  EXPECT_EQ(r->statistics()->channel_message_counts.at(1), 1U);
  EXPECT_EQ(r->schemas().size(), 2U);  // the summary's copies are merged, not duplicated
  EXPECT_EQ(r->channels().size(), 2U);
  EXPECT_EQ(r->skipped_records(), 0U);
  const auto stats = r->topic_stats();
  ASSERT_EQ(stats.size(), 2U);
  EXPECT_EQ(stats[0].topic, "/a");
  EXPECT_EQ(stats[0].schema_name, "sensor_msgs/msg/JointState");
  EXPECT_EQ(stats[0].count, 5U);
  EXPECT_EQ(stats[0].first_log_time_ns, 1000U);
  EXPECT_EQ(stats[0].last_log_time_ns, 1004U);
  EXPECT_EQ(stats[1].count, 1U);

  // The CRCs: DataEnd's covers bytes [0, DataEnd); the Footer's covers [summary_start, footer CRC field).
  const std::size_t footer_crc_at = bytes.size() - 8 - 4;
  uint32_t summary_crc = 0;
  std::memcpy(&summary_crc, bytes.data() + footer_crc_at, 4);
  EXPECT_EQ(summary_crc,
            crc32_update(0, std::span(bytes).subspan(r->summary_start(), footer_crc_at - r->summary_start())));
  const std::size_t data_end_at = r->summary_start() - 13;
  ASSERT_EQ(bytes[data_end_at], 0x0F);
  uint32_t data_crc = 0;
  std::memcpy(&data_crc, bytes.data() + data_end_at + 9, 4);
  EXPECT_EQ(data_crc, crc32_update(0, std::span(bytes).first(data_end_at)));
  const std::string check = "123456789";
  EXPECT_EQ(crc32_update(0, std::span(reinterpret_cast<const uint8_t*>(check.data()), check.size())),
            0xCBF43926U);  // the CRC-32/ISO-HDLC check value
  std::remove(path.c_str());
}

// --- truncation ------------------------------------------------------------------------------------------

// 6 JointState steps 10 ms apart and 3 SafetyEvents; chunked: 15 ms chunks, so 3 chunks.
std::vector<uint8_t> two_channel_sample(bool chunked, McapCompression compression = McapCompression::kNone) {
  const std::string path = temp_path("stream_sample");
  McapWriterOptions opt;
  opt.chunked = chunked;
  opt.compression = compression;
  opt.flush_interval_ms = chunked ? 15 : 0;  // messages 10 ms apart: 3 chunks
  {
    Result<McapWriter> w = McapWriter::open(path, opt);
    EXPECT_TRUE(w.ok());
    const uint16_t js = channel_for<msg::JointState>(*w, "/joint_states");
    const uint16_t ev = channel_for<msg::SafetyEvent>(*w, "/safety");
    for (int i = 0; i < 6; ++i) {
      const uint64_t t = 10'000'000ULL * i;
      EXPECT_TRUE(w->write(js, i, t, t, serialize(joint_state(i))).ok());
      if (i % 2 == 0) {
        EXPECT_TRUE(w->write(ev, i, t + 1, t, serialize(msg::SafetyEvent{{i, 0}, "k", "t"})).ok());
      }
    }
    EXPECT_TRUE(w->close().ok());
    EXPECT_EQ(w->chunk_count(), chunked ? 3U : 0U);
  }
  std::vector<uint8_t> b = slurp(path);
  std::remove(path.c_str());
  return b;
}

// Both layouts: unchunked (every record flushed) and chunked with several small chunks, uncompressed, zstd
// and lz4. For a chunked file a message is complete when its whole chunk is: McapMessage::end_offset is the
// chunk's end; a cut inside a compressed chunk is a truncation, never a decompression problem.
TEST(Mcap, FileCutAtEveryByteReadsExactlyTheCompleteRecords) {
  const std::pair<bool, McapCompression> layouts[] = {{false, McapCompression::kNone},
                                                      {true, McapCompression::kNone},
                                                      {true, McapCompression::kZstd},
                                                      {true, McapCompression::kLz4}};
  for (const auto& [chunked, compression] : layouts) {
    SCOPED_TRACE(std::string(chunked ? "chunked" : "unchunked") + ", compression '" +
                 std::string(compression_name(compression)) + "'");
    const std::vector<uint8_t> bytes = two_channel_sample(chunked, compression);
    Result<McapReader> full = McapReader::parse(bytes);
    ASSERT_TRUE(full.ok());
    ASSERT_EQ(full->messages().size(), 9U);
    EXPECT_EQ(full->chunks().size(), chunked ? 3U : 0U);
    for (const McapChunkInfo& c : full->chunks()) EXPECT_EQ(c.compression, compression_name(compression));
    EXPECT_TRUE(full->problems().empty());
    std::size_t last = 0;
    for (std::size_t cut = 0; cut <= bytes.size(); ++cut) {
      Result<McapReader> r = McapReader::parse(std::span(bytes).first(cut));
      ASSERT_TRUE(r.ok()) << "cut at " << cut << ": " << r.error().message;
      EXPECT_EQ(r->truncated(), cut < bytes.size()) << cut;
      EXPECT_TRUE(r->problems().empty()) << cut;  // a cut is a truncation, never a corrupt chunk
      std::size_t expected = 0;
      for (const McapMessage& m : full->messages()) expected += m.end_offset <= cut ? 1 : 0;
      ASSERT_EQ(r->messages().size(), expected) << "cut at " << cut;
      ASSERT_GE(expected, last) << "cut at " << cut;  // monotone in the cut
      last = expected;
      for (std::size_t k = 0; k < expected; ++k) {
        EXPECT_EQ(r->messages()[k].data, full->messages()[k].data);
        EXPECT_EQ(r->messages()[k].log_time_ns, full->messages()[k].log_time_ns);
      }
      if (expected > 0) {
        EXPECT_EQ(r->channels().size(), 2U);  // declared before their first message
      }
    }
  }
}

TEST(Mcap, UnclosedWriterLeavesAReadablePrefix) {
  // What a crash leaves: the writer never reaches close(); with flush_interval_ms = 0 every message is
  // there (unchunked: flushed after every record; chunked: a chunk per message).
  for (const bool chunked : {false, true}) {
    SCOPED_TRACE(chunked ? "chunked" : "unchunked");
    const std::string path = temp_path("crash");
    std::FILE* copy = nullptr;
    McapWriterOptions opt;
    opt.chunked = chunked;
    opt.flush_interval_ms = 0;
    {
      Result<McapWriter> w = McapWriter::open(path, opt);
      ASSERT_TRUE(w.ok());
      const uint16_t ch = channel_for<msg::TaskState>(*w, "/task");
      for (int i = 0; i < 3; ++i) ASSERT_TRUE(w->write(ch, i, i, i, serialize(msg::TaskState{{i, 0}, "s", "p"})).ok());
      // Snapshot the bytes before the destructor closes the file (as if the process died here).
      const std::vector<uint8_t> mid = slurp(path);
      copy = std::fopen(temp_path("crash_copy").c_str(), "wb");
      ASSERT_NE(copy, nullptr);
      std::fwrite(mid.data(), 1, mid.size(), copy);
      std::fclose(copy);
    }
    Result<McapReader> r = McapReader::open(temp_path("crash_copy"));
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_TRUE(r->truncated());
    EXPECT_FALSE(r->has_data_end());
    EXPECT_EQ(r->messages().size(), 3U);
    Result<std::string> line = r->to_json_line(r->messages()[2]);
    ASSERT_TRUE(line.ok()) << line.error().message;
    const auto j = nlohmann::json::parse(*line);
    EXPECT_EQ(j["topic"], "/task");
    EXPECT_EQ(j["type"], "cellmate_msgs/msg/TaskState");
    EXPECT_EQ(j["msg"]["stamp"]["sec"], 2);
    EXPECT_EQ(j["msg"]["state"], "s");
    // A power cut can leave zeros after the last written block: still the same messages, still truncated.
    std::vector<uint8_t> zeros = slurp(temp_path("crash_copy"));
    zeros.resize(zeros.size() + 100, 0);
    Result<McapReader> z = McapReader::parse(zeros);
    ASSERT_TRUE(z.ok()) << z.error().message;
    EXPECT_TRUE(z->truncated());
    EXPECT_EQ(z->messages().size(), 3U);
    EXPECT_EQ(z->chunks().size(), chunked ? 3U : 0U);
    std::remove(path.c_str());
    std::remove(temp_path("crash_copy").c_str());
  }
}

TEST(Mcap, BufferedFlushingStillGivesAValidPrefixAndAFullFileOnClose) {
  const std::string path = temp_path("buffered");
  McapWriterOptions opt;
  opt.chunked = false;
  opt.flush_interval_ms = 60'000;  // effectively "only when the stdio buffer fills"
  opt.compute_crcs = false;
  Result<McapWriter> w = McapWriter::open(path, opt);
  ASSERT_TRUE(w.ok());
  const uint16_t ch = channel_for<msg::JointState>(*w, "/js");
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(w->write(ch, i, i, i, serialize(joint_state(i))).ok());
  Result<McapReader> mid = McapReader::open(path);  // whatever reached the kernel: a clean prefix
  ASSERT_TRUE(mid.ok()) << mid.error().message;
  EXPECT_TRUE(mid->truncated());
  EXPECT_LT(mid->messages().size(), 100U);
  ASSERT_TRUE(w->close().ok());
  Result<McapReader> done = McapReader::open(path);
  ASSERT_TRUE(done.ok());
  EXPECT_FALSE(done->truncated());
  EXPECT_EQ(done->messages().size(), 100U);
  const std::vector<uint8_t> bytes = slurp(path);
  uint32_t summary_crc = 1;
  std::memcpy(&summary_crc, bytes.data() + bytes.size() - 12, 4);
  EXPECT_EQ(summary_crc, 0U);  // 0 = not available
  std::remove(path.c_str());
}

TEST(Mcap, JsonLinesForJointStateAndWrench) {
  const std::vector<uint8_t> js = serialize(joint_state(2));
  Result<std::string> a = cdr_to_json("sensor_msgs/msg/JointState", js);
  ASSERT_TRUE(a.ok());
  const auto ja = nlohmann::json::parse(*a);
  EXPECT_EQ(ja["name"].size(), 7U);
  EXPECT_EQ(ja["position"][1], 2.1);
  EXPECT_EQ(ja["header"]["frame_id"], "base");
  msg::WrenchStamped w{header(1, "ft"), {{1, 2, 3}, {4, 5, 6}}};
  Result<std::string> b = cdr_to_json("geometry_msgs/msg/WrenchStamped", serialize(w));
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(nlohmann::json::parse(*b)["wrench"]["torque"]["y"], 5.0);
  Result<std::string> c = cdr_to_json("cellmate_msgs/msg/Metric", serialize(msg::Metric{{1, 0}, "f", 2.5, "N"}));
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(nlohmann::json::parse(*c)["unit"], "N");
  EXPECT_FALSE(cdr_to_json("sensor_msgs/msg/PointCloud2", js).ok());              // no JSON decoder for it
  EXPECT_FALSE(cdr_to_json("sensor_msgs/msg/JointState", {js.data(), 10}).ok());  // short
}

// The poses, transforms and controller state the episode log carries read as numbers (they printed as sizes once,
// which left the TCP and box poses unreadable when debugging a run).
TEST(Mcap, JsonLinesForPosesTransformsControlAndGrids) {
  msg::PoseStamped p{header(3, "world"), {{0.1, -0.2, 0.3}, {1.0, 0.0, 0.0, 0.0}}};
  Result<std::string> a = cdr_to_json("geometry_msgs/msg/PoseStamped", serialize(p));
  ASSERT_TRUE(a.ok());
  const auto ja = nlohmann::json::parse(*a);
  EXPECT_EQ(ja["pose"]["position"]["y"], -0.2);
  EXPECT_EQ(ja["pose"]["orientation"]["x"], 1.0);
  EXPECT_EQ(ja["header"]["frame_id"], "world");

  msg::TFMessage tf;
  tf.transforms.push_back({header(1, "world"), "box", {{0.5, 0.25, 0.8}, {0, 0, 0, 1}}});
  tf.transforms.push_back({header(1, "world"), "arm/tcp", {{0.3, 0.0, 1.1}, {0, 0, 0.6, 0.8}}});
  Result<std::string> b = cdr_to_json("tf2_msgs/msg/TFMessage", serialize(tf));
  ASSERT_TRUE(b.ok());
  const auto jb = nlohmann::json::parse(*b);
  ASSERT_EQ(jb["transforms"].size(), 2U);
  EXPECT_EQ(jb["transforms"][1]["child_frame_id"], "arm/tcp");
  EXPECT_EQ(jb["transforms"][0]["transform"]["translation"]["z"], 0.8);
  EXPECT_EQ(jb["transforms"][1]["transform"]["rotation"]["w"], 0.8);

  msg::ControlState cs;
  cs.header = header(2, "world");
  cs.stiffness = {1400, 200, 200, 50, 50, 50};
  cs.separation = std::numeric_limits<double>::quiet_NaN();  // "none": JSON has no NaN
  cs.speed_scale = 0.5;
  cs.warning_distance = 1.25;
  Result<std::string> c = cdr_to_json("cellmate_msgs/msg/ControlState", serialize(cs));
  ASSERT_TRUE(c.ok());
  const auto jc = nlohmann::json::parse(*c);
  EXPECT_EQ(jc["stiffness"][0], 1400.0);
  EXPECT_TRUE(jc["separation"].is_null());
  EXPECT_EQ(jc["speed_scale"], 0.5);
  EXPECT_EQ(jc["warning_distance"], 1.25);
  {  // a log written before warning_distance existed: the message 8 bytes shorter reads with it "none"
    const std::vector<uint8_t> full = serialize(cs);
    ASSERT_GT(full.size(), 8U);
    const Result<msg::ControlState> back =
        deserialize<msg::ControlState>(std::span<const uint8_t>(full.data(), full.size() - 8));
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(back->speed_scale, 0.5);
    EXPECT_TRUE(std::isnan(back->warning_distance));
  }

  msg::OccupancyGrid g;
  g.header = header(4, "box");
  g.info.resolution = 0.01f, g.info.width = 3, g.info.height = 2;
  g.data = {0, 100, -1, 60, 10, -1};
  Result<std::string> d = cdr_to_json("nav_msgs/msg/OccupancyGrid", serialize(g));
  ASSERT_TRUE(d.ok());
  const auto jd = nlohmann::json::parse(*d);
  EXPECT_EQ(jd["info"]["width"], 3);
  EXPECT_EQ(jd["cells"], 6);
  EXPECT_EQ(jd["cells_unknown"], 2);
  EXPECT_EQ(jd["cells_occupied"], 2);
  EXPECT_FALSE(cdr_to_json("tf2_msgs/msg/TFMessage", {serialize(tf).data(), 9}).ok());  // short
}

// --- bad input ---------------------------------------------------------------------------------------

TEST(Mcap, BadFilesAreErrorsNotCrashes) {
  EXPECT_EQ(McapReader::open("/nonexistent/x.mcap").error().code, ErrorCode::kNotFound);
  const std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n', 0, 0, 0, 0};
  Result<McapReader> a = McapReader::parse(png);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.error().code, ErrorCode::kParseError);
  const std::string text = "hello world, not an mcap";
  EXPECT_FALSE(McapReader::parse(std::span(reinterpret_cast<const uint8_t*>(text.data()), text.size())).ok());
  // Right magic, then a record that is not a Header.
  std::vector<uint8_t> no_header = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n', 0x05, 0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_FALSE(McapReader::parse(no_header).ok());
  // A Header whose string length overruns the record.
  std::vector<uint8_t> bad_header = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n', 0x01, 4, 0,
                                     0,    0,   0,   0,   0,   0,    0xFF, 0,    0,    0};
  EXPECT_FALSE(McapReader::parse(bad_header).ok());
  // Random garbage after a valid header: an error or a truncated file, never a crash.
  const std::string path = temp_path("garbage");
  {
    Result<McapWriter> w = McapWriter::open(path);
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE(w->close().ok());
  }
  const std::vector<uint8_t> good = slurp(path);
  std::mt19937 rng(42);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<uint8_t> b(good.begin(), good.begin() + 8 + 9 + 4 + 4 + 4 + 8);  // magic + "ros2"/"cellmate" header
    const int n = static_cast<int>(rng() % 64);
    for (int k = 0; k < n; ++k) b.push_back(static_cast<uint8_t>(rng()));
    if (trial % 3 == 0 && b.size() > 30) b[26] = static_cast<uint8_t>(1 + rng() % 15);  // plausible opcodes
    Result<McapReader> r = McapReader::parse(b);
    if (r.ok()) {
      EXPECT_TRUE(r->truncated() || r->has_footer());
    }
  }
  // Flipped bytes in a real file: never a crash.
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<uint8_t> b = good;
    b[8 + rng() % (b.size() - 8)] ^= static_cast<uint8_t>(1U << (rng() % 8));
    (void)McapReader::parse(b);
  }
  std::remove(path.c_str());
}

TEST(Mcap, WriterRejectsUnknownIds) {
  const std::string path = temp_path("ids");
  Result<McapWriter> w = McapWriter::open(path);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->add_channel("/x", 5), 0xFFFF);       // no such schema
  EXPECT_EQ(w->add_channel("/raw", 0, "json"), 0);  // schema 0 = schemaless is allowed
  EXPECT_FALSE(w->write(1, 0, 0, 0, {}).ok());      // no channel 1
  EXPECT_TRUE(w->write(0, 0, 0, 0, {}).ok());
  EXPECT_FALSE(McapWriter::open("/nonexistent/dir/x.mcap").ok());
  ASSERT_TRUE(w->close().ok());
  std::remove(path.c_str());
}

// --- chunked layout, checked record by record --------------------------------------------------------

// An independent record walker (not McapReader): opcode, offset, content.
struct RawRecord {
  uint8_t op;
  uint64_t pos;
  std::span<const uint8_t> content;
};
std::vector<RawRecord> raw_records(std::span<const uint8_t> b, uint64_t from, uint64_t to) {
  std::vector<RawRecord> out;
  for (uint64_t p = from; p + 9 <= to;) {
    uint64_t len = 0;
    std::memcpy(&len, b.data() + p + 1, 8);
    if (len > to - p - 9) break;
    out.push_back({b[p], p, b.subspan(p + 9, len)});
    p += 9 + len;
  }
  return out;
}
template <typename T>
T at(std::span<const uint8_t> c, std::size_t off) {
  T v{};
  std::memcpy(&v, c.data() + off, sizeof(T));
  return v;
}

// A chunk's records decoded with the libraries directly (not mcap_compression.cpp): zstd frame, LZ4 frame.
std::vector<uint8_t> independent_decompress(std::string_view name, std::span<const uint8_t> in, uint64_t size) {
  std::vector<uint8_t> out(size);
  if (name == "zstd") {
    EXPECT_EQ(ZSTD_decompress(out.data(), out.size(), in.data(), in.size()), size);
  } else if (name == "lz4") {
    LZ4F_dctx* d = nullptr;
    EXPECT_FALSE(LZ4F_isError(LZ4F_createDecompressionContext(&d, LZ4F_VERSION)));
    std::size_t dst = out.size(), src = in.size();
    EXPECT_EQ(LZ4F_decompress(d, out.data(), &dst, in.data(), &src, nullptr), 0U);  // 0: the frame is complete
    EXPECT_EQ(dst, size);
    EXPECT_EQ(src, in.size());
    LZ4F_freeDecompressionContext(d);
  } else {
    out.assign(in.begin(), in.end());
  }
  return out;
}

TEST(Mcap, ChunkedLayoutHasConsistentIndexes) {
  for (const McapCompression compression : {McapCompression::kNone, McapCompression::kZstd, McapCompression::kLz4}) {
    const std::string name(compression_name(compression));
    SCOPED_TRACE("compression '" + name + "'");
    const std::string path = temp_path("layout");
    McapWriterOptions opt;  // the defaults (chunked, 100 ms chunks) but for the compression
    opt.compression = compression;
    {
      Result<McapWriter> w = McapWriter::open(path, opt);
      ASSERT_TRUE(w.ok());
      const uint16_t js = channel_for<msg::JointState>(*w, "/js");
      const uint16_t ws = channel_for<msg::WrenchStamped>(*w, "/ws");
      for (int i = 0; i < 1000; ++i) {  // 1 s at 1 kHz: 100 ms chunks -> 10 chunks
        const uint64_t t = 1'000'000ULL * static_cast<uint64_t>(i);
        ASSERT_TRUE(w->write(js, i, t, t, serialize(joint_state(i))).ok());
        if (i % 4 == 0) {
          ASSERT_TRUE(w->write(ws, i, t, t, serialize(msg::WrenchStamped{header(i, "f"), {}})).ok());
        }
      }
      const uint16_t late = channel_for<msg::Metric>(*w, "/late");  // a channel added mid-chunk
      ASSERT_TRUE(w->write(late, 0, 999'500'000, 0, serialize(msg::Metric{{0, 0}, "m", 1, "s"})).ok());
      ASSERT_TRUE(w->close().ok());
      EXPECT_EQ(w->chunk_count(), 10U);
    }
    const std::vector<uint8_t> b = slurp(path);
    const uint64_t summary_start = at<uint64_t>(b, b.size() - 8 - 20);
    const uint64_t summary_offset_start = at<uint64_t>(b, b.size() - 8 - 12);
    const auto data = raw_records(b, 8, summary_start);
    const auto summary = raw_records(b, summary_start, b.size() - 8);
    ASSERT_FALSE(data.empty());
    EXPECT_EQ(data.back().op, 0x0F);  // DataEnd ends the data section
    // Data section: Chunk records, each followed by one MessageIndex per channel in it whose entries point
    // at Message records of that channel and log time inside the chunk.
    std::vector<RawRecord> chunks;
    std::vector<std::vector<uint8_t>> chunk_records;  // decompressed
    uint64_t messages = 0;
    bool schema_or_channel_in_chunk = false;
    for (std::size_t k = 0; k < data.size(); ++k) {
      if (data[k].op != 0x06) continue;
      chunks.push_back(data[k]);
      const auto c = data[k].content;
      const uint64_t start = at<uint64_t>(c, 0), end = at<uint64_t>(c, 8), size = at<uint64_t>(c, 16);
      const uint32_t crc = at<uint32_t>(c, 24);
      const uint32_t name_len = at<uint32_t>(c, 28);  // compression string; 1 kHz joint states do compress
      ASSERT_EQ(std::string(reinterpret_cast<const char*>(c.data() + 32), name_len), name);
      const uint64_t stored = at<uint64_t>(c, 32 + name_len);
      ASSERT_EQ(40 + name_len + stored, c.size());
      if (compression == McapCompression::kNone) {
        ASSERT_EQ(stored, size);
      } else {
        EXPECT_LT(stored, size / 2);  // measured ~4-8x on these messages
      }
      chunk_records.push_back(independent_decompress(name, c.subspan(40 + name_len, stored), size));
      const std::span<const uint8_t> recs = chunk_records.back();
      EXPECT_EQ(crc, crc32_update(0, recs));                                    // the CRC of the uncompressed records
      std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> in_chunk;  // channel -> (time, offset)
      for (const RawRecord& m : raw_records(recs, 0, recs.size())) {
        if (m.op != 0x05) {
          schema_or_channel_in_chunk = true;
          continue;
        }
        const uint64_t t = at<uint64_t>(m.content, 6);
        EXPECT_GE(t, start);
        EXPECT_LE(t, end);
        in_chunk[at<uint16_t>(m.content, 0)].emplace_back(t, m.pos);
        ++messages;
      }
      std::size_t j = k + 1;
      for (; j < data.size() && data[j].op == 0x07; ++j) {
        const auto mi = data[j].content;
        const uint16_t ch = at<uint16_t>(mi, 0);
        const uint32_t n = at<uint32_t>(mi, 2);
        std::vector<std::pair<uint64_t, uint64_t>> entries;
        for (uint32_t e = 0; e < n; e += 16) entries.emplace_back(at<uint64_t>(mi, 6 + e), at<uint64_t>(mi, 14 + e));
        EXPECT_EQ(entries, in_chunk[ch]) << "chunk at " << data[k].pos << ", channel " << ch;
        in_chunk.erase(ch);
      }
      EXPECT_TRUE(in_chunk.empty()) << "channels without a MessageIndex after the chunk at " << data[k].pos;
    }
    EXPECT_FALSE(schema_or_channel_in_chunk);  // they are written outside chunks, before them
    EXPECT_EQ(chunks.size(), 10U);
    EXPECT_EQ(messages, 1000U + 250U + 1U);
    // Summary: ChunkIndex records match the chunks; SummaryOffset groups cover records of their opcode.
    std::vector<RawRecord> chunk_indexes;
    for (const RawRecord& r : summary) {
      if (r.op == 0x08) chunk_indexes.push_back(r);
    }
    ASSERT_EQ(chunk_indexes.size(), chunks.size());
    for (std::size_t k = 0; k < chunks.size(); ++k) {
      const auto ci = chunk_indexes[k].content;
      const auto ch = chunks[k].content;
      EXPECT_EQ(at<uint64_t>(ci, 0), at<uint64_t>(ch, 0));  // message_start_time
      EXPECT_EQ(at<uint64_t>(ci, 8), at<uint64_t>(ch, 8));  // message_end_time
      EXPECT_EQ(at<uint64_t>(ci, 16), chunks[k].pos);       // chunk_start_offset
      EXPECT_EQ(at<uint64_t>(ci, 24), 9 + ch.size());       // chunk_length, opcode and length included
      const uint32_t map_len = at<uint32_t>(ci, 32);
      uint64_t index_bytes = 0;
      for (uint32_t e = 0; e < map_len; e += 10) {
        const uint16_t channel = at<uint16_t>(ci, 36 + e);
        const uint64_t off = at<uint64_t>(ci, 38 + e);
        ASSERT_LT(off + 11, b.size());
        EXPECT_EQ(b[off], 0x07);
        EXPECT_EQ(at<uint16_t>(b, off + 9), channel);
        index_bytes += 9 + at<uint64_t>(b, off + 1);
      }
      EXPECT_EQ(at<uint64_t>(ci, 36 + map_len), index_bytes);  // message_index_length
      const uint32_t name_len = at<uint32_t>(ci, 44 + map_len);
      EXPECT_EQ(std::string(reinterpret_cast<const char*>(ci.data() + 48 + map_len), name_len), name);
      EXPECT_EQ(at<uint64_t>(ci, 48 + map_len + name_len), at<uint64_t>(ch, 32 + name_len));  // compressed_size
      EXPECT_EQ(at<uint64_t>(ci, 56 + map_len + name_len), at<uint64_t>(ch, 16));             // uncompressed_size
      EXPECT_EQ(ci.size(), 64 + map_len + name_len);
    }
    std::map<uint8_t, int> groups;
    for (const RawRecord& r : raw_records(b, summary_offset_start, b.size() - 8)) {
      if (r.op != 0x0E) continue;
      const uint8_t op = r.content[0];
      const auto in_group =
          raw_records(b, at<uint64_t>(r.content, 1), at<uint64_t>(r.content, 1) + at<uint64_t>(r.content, 9));
      ASSERT_FALSE(in_group.empty());
      for (const RawRecord& g : in_group) EXPECT_EQ(g.op, op);
      groups[op] = static_cast<int>(in_group.size());
    }
    EXPECT_EQ(groups, (std::map<uint8_t, int>{{0x03, 3}, {0x04, 3}, {0x08, 10}, {0x0B, 1}}));
    // McapReader agrees.
    Result<McapReader> r = McapReader::parse(b);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_FALSE(r->truncated());
    EXPECT_EQ(r->messages().size(), 1251U);
    EXPECT_EQ(r->chunks().size(), 10U);
    EXPECT_EQ(r->chunk_index_count(), 10U);
    EXPECT_TRUE(r->chunks()[0].crc_checked);
    EXPECT_EQ(r->chunks()[0].compression, name);
    EXPECT_TRUE(r->problems().empty());
    ASSERT_TRUE(r->statistics().has_value());
    EXPECT_EQ(r->statistics()->chunk_count, 10U);
    EXPECT_EQ(r->statistics()->channel_message_counts.at(1), 250U);
    EXPECT_EQ(r->statistics()->message_end_time, 999'500'000U);
    EXPECT_EQ(r->skipped_records(), 0U);
    std::remove(path.c_str());
  }
}

TEST(Mcap, ChunkSizeLimitClosesChunksEarly) {
  const std::string path = temp_path("chunksize");
  McapWriterOptions opt;
  opt.flush_interval_ms = 1'000'000;  // only the size limit applies
  opt.chunk_size = 4096;
  Result<McapWriter> w = McapWriter::open(path, opt);
  ASSERT_TRUE(w.ok());
  const uint16_t js = channel_for<msg::JointState>(*w, "/js");
  const std::size_t record = 9 + 22 + serialize(joint_state(0)).size();
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(w->write(js, i, i, i, serialize(joint_state(0))).ok());
  const std::size_t per_chunk = (4096 + record - 1) / record;  // closed by the write that reaches 4096
  EXPECT_EQ(w->chunk_count(), 100 / per_chunk);
  ASSERT_TRUE(w->close().ok());
  EXPECT_EQ(w->chunk_count(), (100 + per_chunk - 1) / per_chunk);
  Result<McapReader> r = McapReader::open(path);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->messages().size(), 100U);
  std::remove(path.c_str());
}

TEST(Mcap, OpenChunkIsLostOnACrashUntilFlushed) {
  const std::string path = temp_path("openchunk");
  McapWriterOptions opt;
  opt.flush_interval_ms = 60'000;
  Result<McapWriter> w = McapWriter::open(path, opt);
  ASSERT_TRUE(w.ok());
  const uint16_t ch = channel_for<msg::JointState>(*w, "/js");
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(w->write(ch, i, 1'000'000ULL * i, 0, serialize(joint_state(i))).ok());
  Result<McapReader> mid = McapReader::open(path);  // the schema and channel are there, no message yet
  ASSERT_TRUE(mid.ok()) << mid.error().message;
  EXPECT_TRUE(mid->truncated());
  EXPECT_EQ(mid->channels().size(), 1U);
  EXPECT_EQ(mid->messages().size(), 0U);
  ASSERT_TRUE(w->flush().ok());
  Result<McapReader> flushed = McapReader::open(path);
  ASSERT_TRUE(flushed.ok());
  EXPECT_TRUE(flushed->truncated());
  EXPECT_EQ(flushed->messages().size(), 100U);
  EXPECT_EQ(flushed->chunks().size(), 1U);
  // A moved writer keeps its open chunk.
  ASSERT_TRUE(w->write(ch, 100, 200'000'000, 0, serialize(joint_state(100))).ok());
  McapWriter moved = std::move(*w);
  ASSERT_TRUE(moved.close().ok());
  Result<McapReader> done = McapReader::open(path);
  ASSERT_TRUE(done.ok());
  EXPECT_FALSE(done->truncated());
  EXPECT_EQ(done->messages().size(), 101U);
  EXPECT_EQ(done->chunks().size(), 2U);
  std::remove(path.c_str());
}

std::vector<uint8_t> chunked_sample(const std::string& name, int n, uint32_t flush_ms, bool crcs = true,
                                    McapCompression compression = McapCompression::kNone) {
  const std::string path = temp_path(name);
  McapWriterOptions opt;
  opt.flush_interval_ms = flush_ms;
  opt.compute_crcs = crcs;
  opt.compression = compression;
  {
    Result<McapWriter> w = McapWriter::open(path, opt);
    EXPECT_TRUE(w.ok());
    const uint16_t js = channel_for<msg::JointState>(*w, "/js");
    const uint16_t ev = channel_for<msg::TaskState>(*w, "/task");
    for (int i = 0; i < n; ++i) {
      const uint64_t t = 1'000'000ULL * static_cast<uint64_t>(i);
      EXPECT_TRUE(w->write(js, i, t, t, serialize(joint_state(i))).ok());
      if (i % 3 == 0) {
        EXPECT_TRUE(w->write(ev, i, t, t, serialize(msg::TaskState{{i, 0}, "a", "b"})).ok());
      }
    }
    EXPECT_TRUE(w->close().ok());
  }
  std::vector<uint8_t> b = slurp(path);
  std::remove(path.c_str());
  return b;
}

TEST(Mcap, CorruptChunkIsReportedAndTheOthersStillRead) {
  const std::vector<uint8_t> good = chunked_sample("corrupt", 40, 10);  // 10 ms chunks: 4 chunks
  Result<McapReader> full = McapReader::parse(good);
  ASSERT_TRUE(full.ok());
  ASSERT_EQ(full->chunks().size(), 4U);
  const McapChunkInfo second = full->chunks()[1];
  std::vector<uint8_t> bad = good;
  bad[second.end_offset - 5] ^= 0x10;  // inside the last message's data of the second chunk
  Result<McapReader> r = McapReader::parse(bad);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->problems().size(), 1U);
  EXPECT_NE(r->problems()[0].find("chunk at byte " + std::to_string(second.offset) + ": CRC mismatch"),
            std::string::npos)
      << r->problems()[0];
  EXPECT_EQ(r->chunks().size(), 3U);
  EXPECT_EQ(r->messages().size(), full->messages().size() - second.message_count);
  EXPECT_EQ(r->messages().back().data, full->messages().back().data);  // the chunks after it are read
  EXPECT_FALSE(r->truncated());
  // Without CRCs (0 = not available) the same flip goes unnoticed: the reader can only check what exists.
  const std::vector<uint8_t> nocrc = chunked_sample("corrupt_nocrc", 40, 10, false);
  Result<McapReader> n = McapReader::parse(nocrc);
  ASSERT_TRUE(n.ok());
  EXPECT_FALSE(n->chunks()[0].crc_checked);
  // A chunk whose uncompressed_size disagrees with its records' length: reported, skipped.
  std::vector<uint8_t> sized = good;
  const uint64_t c0 = full->chunks()[0].offset;
  sized[c0 + 9 + 16] ^= 0x01;  // Chunk content: start u64, end u64, uncompressed_size u64 at 16
  Result<McapReader> z = McapReader::parse(sized);
  ASSERT_TRUE(z.ok());
  ASSERT_EQ(z->problems().size(), 1U);
  EXPECT_NE(z->problems()[0].find("uncompressed_size"), std::string::npos) << z->problems()[0];
  EXPECT_EQ(z->chunks().size(), 3U);
}

// Fuzz-like: every prefix of a small chunked file reads (monotone message counts, never an error), and
// random byte flips never crash the reader; with CRCs, a flip can hide messages, never invent them.
TEST(Mcap, ChunkedFilePrefixesAndByteFlipsNeverCrash) {
  for (const McapCompression compression : {McapCompression::kNone, McapCompression::kZstd, McapCompression::kLz4}) {
    SCOPED_TRACE("compression '" + std::string(compression_name(compression)) + "'");
    const std::vector<uint8_t> good = chunked_sample("fuzz", 30, 5, true, compression);
    Result<McapReader> full = McapReader::parse(good);
    ASSERT_TRUE(full.ok());
    ASSERT_GE(full->chunks().size(), 5U);
    std::size_t last = 0;
    for (std::size_t cut = 0; cut < good.size(); ++cut) {
      Result<McapReader> r = McapReader::parse(std::span(good).first(cut));
      ASSERT_TRUE(r.ok()) << cut << ": " << r.error().message;
      ASSERT_TRUE(r->truncated());
      ASSERT_GE(r->messages().size(), last) << cut;
      last = r->messages().size();
    }
    EXPECT_EQ(last, full->messages().size());  // every message is complete before the summary
    std::mt19937 rng(7);
    int errors = 0, with_problems = 0;
    for (int trial = 0; trial < 3000; ++trial) {
      std::vector<uint8_t> b = good;
      const int flips = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < flips; ++k) b[rng() % b.size()] ^= static_cast<uint8_t>(1U << (rng() % 8));
      Result<McapReader> r = McapReader::parse(b);
      if (!r.ok()) {
        ++errors;
        EXPECT_FALSE(r.error().message.empty());
        continue;
      }
      with_problems += r->problems().empty() ? 0 : 1;
      // Counted over chunks (CRC-checked): a flip of a MessageIndex opcode (0x07 -> 0x05) does make a
      // top-level "Message" of the index bytes, which only DataEnd's data_section_crc could catch.
      uint64_t in_chunks = 0;
      for (const McapChunkInfo& c : r->chunks()) in_chunks += c.message_count;
      EXPECT_LE(in_chunks, full->messages().size()) << trial;
    }
    EXPECT_GT(with_problems, 0);  // the flips did hit chunks, and were detected
    (void)errors;
  }
}

TEST(Mcap, Crc32SlicingMatchesTheBytewiseDefinition) {
  std::mt19937 rng(3);
  std::vector<uint8_t> data(1000);
  for (uint8_t& v : data) v = static_cast<uint8_t>(rng());
  const auto bytewise = [](std::span<const uint8_t> d) {
    uint32_t c = 0xFFFFFFFFU;
    for (uint8_t byte : d) {
      c ^= byte;
      for (int k = 0; k < 8; ++k) c = (c & 1U) ? (0xEDB88320U ^ (c >> 1)) : (c >> 1);
    }
    return ~c;
  };
  for (std::size_t n : {0UL, 1UL, 7UL, 8UL, 9UL, 63UL, 1000UL}) {
    const auto d = std::span(data).first(n);
    EXPECT_EQ(crc32_update(0, d), bytewise(d)) << n;
    const std::size_t split = n / 3;
    EXPECT_EQ(crc32_update(crc32_update(0, d.first(split)), d.subspan(split)), bytewise(d)) << n;
    EXPECT_EQ(crc32_combine(crc32_update(0, d.first(split)), crc32_update(0, d.subspan(split)), n - split), bytewise(d))
        << n;
  }
}

// --- McapStream: the same messages as McapReader, from the file, one chunk at a time ----------------------

struct Streamed {
  McapLog log;
  std::vector<McapMessage> messages;
};

// `bytes` written to a file and streamed back; the callback sees the schema of the message's channel.
Result<Streamed> stream_bytes(std::span<const uint8_t> bytes) {
  const std::string path = temp_path("stream");
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  Streamed s;
  auto log = McapStream::read(
      path, [&s](const McapLog& log, const McapChannel& c, const McapSchema* sc, const McapMessageView& v) {
        EXPECT_EQ(c.id, v.channel_id);
        EXPECT_EQ(sc, log.schema(c.schema_id));
        s.messages.push_back(
            {v.channel_id, v.sequence, v.log_time_ns, v.publish_time_ns, {v.data.begin(), v.data.end()}, v.end_offset});
      });
  std::remove(path.c_str());
  if (!log) return log.error();
  s.log = std::move(*log);
  return s;
}

// The streamed read of `bytes` equals McapReader::parse of them: messages (all fields, order), truncation,
// chunks, problems, schemas, channels, statistics; or both fail with the same message.
void expect_stream_equals_whole_file(std::span<const uint8_t> bytes, const std::string& what) {
  SCOPED_TRACE(what);
  Result<McapReader> r = McapReader::parse(bytes);
  Result<Streamed> s = stream_bytes(bytes);
  ASSERT_EQ(r.ok(), s.ok()) << (r.ok() ? "" : r.error().message) << " / " << (s.ok() ? "" : s.error().message);
  if (!r.ok()) {
    EXPECT_EQ(r.error().message, s.error().message);
    return;
  }
  ASSERT_EQ(s->messages.size(), r->messages().size())
      << (r->problems().empty() ? "" : r->problems()[0]) << " / "
      << (s->log.problems().empty() ? "" : s->log.problems()[0]) << " / " << s->log.truncation();
  EXPECT_EQ(s->log.message_count(), r->messages().size());
  for (std::size_t i = 0; i < s->messages.size(); ++i) {
    const McapMessage &a = s->messages[i], &b = r->messages()[i];
    ASSERT_EQ(a.channel_id, b.channel_id) << i;
    ASSERT_EQ(a.sequence, b.sequence) << i;
    ASSERT_EQ(a.log_time_ns, b.log_time_ns) << i;
    ASSERT_EQ(a.publish_time_ns, b.publish_time_ns) << i;
    ASSERT_EQ(a.end_offset, b.end_offset) << i;
    ASSERT_EQ(a.data, b.data) << i;
  }
  EXPECT_EQ(s->log.truncated(), r->truncated());
  EXPECT_EQ(s->log.truncation(), r->truncation());
  EXPECT_EQ(s->log.problems(), r->problems());
  EXPECT_EQ(s->log.chunks().size(), r->chunks().size());
  EXPECT_EQ(s->log.schemas().size(), r->schemas().size());
  EXPECT_EQ(s->log.channels().size(), r->channels().size());
  EXPECT_EQ(s->log.has_footer(), r->has_footer());
  EXPECT_EQ(s->log.statistics().has_value(), r->statistics().has_value());
  EXPECT_EQ(s->log.skipped_records(), r->skipped_records());
}

TEST(McapStream, DeliversExactlyTheWholeFileReadersMessagesAtEveryCut) {
  for (const bool chunked : {false, true}) {
    const std::vector<uint8_t> bytes = two_channel_sample(chunked);
    const std::string layout = chunked ? "chunked" : "unchunked";
    expect_stream_equals_whole_file(bytes, layout + " complete");
    Result<Streamed> whole = stream_bytes(bytes);
    ASSERT_TRUE(whole.ok());
    EXPECT_EQ(whole->messages.size(), 9U);
    for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
      expect_stream_equals_whole_file(std::span(bytes).first(cut), layout + " cut at " + std::to_string(cut));
    }
  }
}

TEST(McapStream, BadChunksAndByteFlipsGiveTheSameResultAsTheWholeFileReader) {
  const std::vector<uint8_t> good = chunked_sample("stream_corrupt", 40, 10);  // 4 chunks
  Result<McapReader> full = McapReader::parse(good);
  ASSERT_TRUE(full.ok());
  ASSERT_EQ(full->chunks().size(), 4U);
  std::vector<uint8_t> bad = good;
  bad[full->chunks()[1].end_offset - 5] ^= 0x10;  // a CRC mismatch in the second chunk
  expect_stream_equals_whole_file(bad, "bad CRC in the second chunk");
  Result<Streamed> s = stream_bytes(bad);
  ASSERT_TRUE(s.ok());
  ASSERT_EQ(s->log.problems().size(), 1U);
  EXPECT_EQ(s->messages.size(), full->messages().size() - full->chunks()[1].message_count);
  // Random flips anywhere (headers, lengths, chunk content, summary): the same messages or the same error.
  std::mt19937 rng(11);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint8_t> b = good;
    const int flips = 1 + static_cast<int>(rng() % 3);
    for (int k = 0; k < flips; ++k) b[rng() % b.size()] ^= static_cast<uint8_t>(1U << (rng() % 8));
    expect_stream_equals_whole_file(b, "flip trial " + std::to_string(trial));
  }
}

TEST(McapStream, SummaryStatisticsAreReadThroughTheFooter) {
  const std::vector<uint8_t> good = chunked_sample("stream_stats", 40, 10);
  Result<McapReader> full = McapReader::parse(good);
  ASSERT_TRUE(full.ok());
  ASSERT_TRUE(full->statistics().has_value());
  const std::string path = temp_path("stream_stats_file");
  const auto write = [&path](std::span<const uint8_t> b) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  };
  write(good);
  auto st = McapStream::summary_statistics(path);
  ASSERT_TRUE(st.ok()) << st.error().message;
  ASSERT_TRUE(st->has_value());
  EXPECT_EQ((*st)->message_count, full->messages().size());
  EXPECT_EQ((*st)->channel_message_counts, full->statistics()->channel_message_counts);
  EXPECT_EQ((*st)->message_end_time, full->statistics()->message_end_time);
  // A cut log has no Footer: no statistics (the caller counts for itself), whatever the cut.
  for (const std::size_t cut : {std::size_t(0), std::size_t(5), good.size() / 2, good.size() - 1}) {
    write(std::span(good).first(cut));
    auto c = McapStream::summary_statistics(path);
    ASSERT_TRUE(c.ok()) << cut;
    EXPECT_FALSE(c->has_value()) << cut;
  }
  // Not a file: an error, as McapReader::open says.
  EXPECT_FALSE(McapStream::summary_statistics(temp_path("does_not_exist")).ok());
  EXPECT_FALSE(McapStream::read(std::filesystem::temp_directory_path().string(), {}).ok());
  std::remove(path.c_str());
}

TEST(Mcap, EmptyChunkedFileHasNoChunkIndexes) {
  const std::string path = temp_path("empty");
  {
    Result<McapWriter> w = McapWriter::open(path);
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE(w->flush().ok());  // nothing open: no empty chunk
    ASSERT_TRUE(w->close().ok());
    EXPECT_EQ(w->chunk_count(), 0U);
  }
  Result<McapReader> r = McapReader::open(path);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->truncated());
  EXPECT_TRUE(r->chunks().empty());
  ASSERT_TRUE(r->statistics().has_value());
  EXPECT_EQ(r->statistics()->chunk_count, 0U);
  std::remove(path.c_str());
}

// --- compression -----------------------------------------------------------------------------------------

// Bytes that compress (8-byte words drawn from 16 random ones, as repetitive as serialized messages) or
// not (uniform random), of length n.
std::vector<uint8_t> sample_bytes(std::mt19937& rng, std::size_t n, bool compressible) {
  static const std::vector<uint8_t> words = [] {
    std::mt19937 g(1);
    std::vector<uint8_t> w(16 * 8);
    for (uint8_t& v : w) v = static_cast<uint8_t>(g());
    return w;
  }();
  std::vector<uint8_t> b(n);
  for (std::size_t i = 0; i < n; i += 8) {
    const std::size_t word = 8 * (rng() % 16);
    for (std::size_t k = i; k < std::min(n, i + 8); ++k) {
      b[k] = compressible ? words[word + k - i] : static_cast<uint8_t>(rng());
    }
  }
  return b;
}

TEST(McapCompression, NamesAndRoundTrips) {
  for (const McapCompression c : {McapCompression::kNone, McapCompression::kZstd, McapCompression::kLz4}) {
    EXPECT_EQ(compression_from_name(compression_name(c)), c);
  }
  EXPECT_EQ(compression_name(McapCompression::kZstd), "zstd");
  EXPECT_EQ(compression_name(McapCompression::kLz4), "lz4");
  EXPECT_EQ(compression_name(McapCompression::kNone), "");
  EXPECT_FALSE(compression_from_name("none").has_value());  // a CLI spelling, not an MCAP name
  EXPECT_FALSE(compression_from_name("bz2").has_value());
  std::mt19937 rng(11);
  McapCompressor own;  // a compressor of its own and the per-thread one of compress() agree
  for (const McapCompression c : {McapCompression::kNone, McapCompression::kZstd, McapCompression::kLz4}) {
    for (const std::size_t n : {1UL, 100UL, 65'536UL, 65'537UL, 1'500'000UL}) {
      for (const bool compressible : {true, false}) {
        SCOPED_TRACE(std::string(compression_name(c)) + " n=" + std::to_string(n) +
                     (compressible ? " text" : " random"));
        const std::vector<uint8_t> in = sample_bytes(rng, n, compressible);
        std::vector<uint8_t> z, z2, back(3, 0xAB);  // `back` starts non-empty: it is resized exactly
        ASSERT_TRUE(compress(c, in, z).ok());
        ASSERT_TRUE(own.compress(c, in, z2).ok());
        EXPECT_EQ(z, z2);
        if (c != McapCompression::kNone && compressible && n >= 65'536) {
          EXPECT_LT(z.size(), n / 2);
        }
        ASSERT_TRUE(decompress(compression_name(c), z, n, back).ok());
        EXPECT_EQ(back, in);
        // The other library's output is a different format: an error, not garbage.
        if (c != McapCompression::kNone) {
          const char* other = c == McapCompression::kZstd ? "lz4" : "zstd";
          EXPECT_FALSE(decompress(other, z, n, back).ok());
        }
      }
    }
  }
}

TEST(McapCompression, SizeMismatchCorruptDataAndUnknownNamesAreErrors) {
  std::mt19937 rng(5);
  const std::vector<uint8_t> in = sample_bytes(rng, 10'000, true);
  std::vector<uint8_t> out;
  for (const McapCompression c : {McapCompression::kZstd, McapCompression::kLz4}) {
    const std::string name(compression_name(c));
    SCOPED_TRACE(name);
    std::vector<uint8_t> z;
    ASSERT_TRUE(compress(c, in, z).ok());
    EXPECT_FALSE(decompress(name, z, in.size() - 1, out).ok());      // more data than the size says
    EXPECT_FALSE(decompress(name, z, in.size() + 1, out).ok());      // less
    EXPECT_FALSE(decompress(name, z, uint64_t{1} << 60, out).ok());  // absurd: refused before allocating
    EXPECT_FALSE(decompress(name, std::span(z).first(z.size() - 1), in.size(), out).ok());  // truncated
    EXPECT_FALSE(decompress(name, std::span(z).first(z.size() / 2), in.size(), out).ok());
    EXPECT_FALSE(decompress(name, {}, in.size(), out).ok());
    int undetected = 0;
    for (int trial = 0; trial < 300; ++trial) {  // random flips: an error, or (rarely) other bytes; never a crash
      std::vector<uint8_t> bad = z;
      bad[rng() % bad.size()] ^= static_cast<uint8_t>(1U << (rng() % 8));
      const Status st = decompress(name, bad, in.size(), out);
      if (st.ok() && out != in) ++undetected;  // the chunk CRC is what catches these in a file
    }
    (void)undetected;
    ASSERT_TRUE(decompress(name, z, in.size(), out).ok());  // the context recovered from the errors
    EXPECT_EQ(out, in);
  }
  const Status unknown = decompress("bz2", in, in.size(), out);
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().message, "unsupported compression 'bz2'");
  EXPECT_FALSE(decompress("", in, in.size() + 1, out).ok());  // uncompressed: the length must match too
}

// Random messages (lengths 0..3000, compressible and random payloads, four channels, out-of-order log times)
// over many chunks, for each compression: the reader gives back every message as written.
TEST(Mcap, CompressedRoundTripOfRandomMessagesOverManyChunks) {
  std::uintmax_t size_none = 0;
  for (const McapCompression compression : {McapCompression::kNone, McapCompression::kZstd, McapCompression::kLz4}) {
    const std::string name(compression_name(compression));
    SCOPED_TRACE("compression '" + name + "'");
    const std::string path = temp_path("random_" + name);
    std::mt19937 rng(42);  // the same messages for every compression
    struct Written {
      uint16_t channel;
      uint32_t seq;
      uint64_t log_time;
      std::vector<uint8_t> data;
    };
    std::vector<Written> written;
    McapWriterOptions opt;
    opt.compression = compression;
    opt.flush_interval_ms = 20;
    opt.chunk_size = 16 * 1024;
    {
      Result<McapWriter> w = McapWriter::open(path, opt);
      ASSERT_TRUE(w.ok());
      std::vector<uint16_t> channels;
      const uint16_t schema = w->add_schema("x/msg/Blob", "ros2msg", std::string("uint8[] data"));
      for (int c = 0; c < 4; ++c) channels.push_back(w->add_channel("/blob" + std::to_string(c), schema));
      for (uint32_t i = 0; i < 3000; ++i) {
        const uint16_t ch = channels[rng() % 4];
        const uint64_t t = 1'000'000ULL * i + rng() % 3'000'000;  // not monotone
        written.push_back({ch, i, t, sample_bytes(rng, rng() % 3001, rng() % 4 != 0)});
        ASSERT_TRUE(w->write(ch, i, t, t / 2, written.back().data).ok());
      }
      ASSERT_TRUE(w->close().ok());
      EXPECT_GT(w->chunk_count(), 100U);
    }
    Result<McapReader> r = McapReader::open(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_FALSE(r->truncated());
    EXPECT_TRUE(r->problems().empty()) << r->problems().front();
    ASSERT_EQ(r->messages().size(), written.size());
    for (std::size_t k = 0; k < written.size(); ++k) {
      const McapMessage& m = r->messages()[k];
      ASSERT_EQ(m.channel_id, written[k].channel) << k;
      ASSERT_EQ(m.sequence, written[k].seq) << k;
      ASSERT_EQ(m.log_time_ns, written[k].log_time) << k;
      ASSERT_EQ(m.publish_time_ns, written[k].log_time / 2) << k;
      ASSERT_EQ(m.data, written[k].data) << k;
    }
    std::size_t compressed = 0;
    for (const McapChunkInfo& c : r->chunks()) {
      EXPECT_TRUE(c.crc_checked);
      compressed += c.compression == name ? 1 : 0;
      EXPECT_TRUE(c.compression == name || c.compression.empty()) << c.compression;
    }
    EXPECT_EQ(compressed, r->chunks().size());  // three quarters of the payloads compress: every chunk shrinks
    const std::uintmax_t size = std::filesystem::file_size(path);
    if (compression == McapCompression::kNone) {
      size_none = size;
    } else {
      EXPECT_LT(size, size_none * 6 / 10) << name;
    }
    std::remove(path.c_str());
  }
}

TEST(McapWriter, IncompressibleChunksAreStoredUncompressed) {
  const std::string path = temp_path("incompressible");
  std::mt19937 rng(9);
  McapWriterOptions opt;      // zstd
  opt.flush_interval_ms = 0;  // one chunk per message
  {
    Result<McapWriter> w = McapWriter::open(path, opt);
    ASSERT_TRUE(w.ok());
    const uint16_t ch = w->add_channel("/noise", w->add_schema("x/msg/Blob", "ros2msg", std::string("uint8[] data")));
    ASSERT_TRUE(w->write(ch, 0, 0, 0, sample_bytes(rng, 5000, false)).ok());
    ASSERT_TRUE(w->write(ch, 1, 1, 1, sample_bytes(rng, 5000, true)).ok());
    ASSERT_TRUE(w->close().ok());
  }
  Result<McapReader> r = McapReader::open(path);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->chunks().size(), 2U);
  EXPECT_EQ(r->chunks()[0].compression, "");  // zstd would have made it larger
  EXPECT_EQ(r->chunks()[1].compression, "zstd");
  EXPECT_EQ(r->messages().size(), 2U);
  std::remove(path.c_str());
}

// A compressed chunk whose bytes are damaged, whose CRC disagrees after a clean decompression, or whose
// uncompressed_size is wrong: reported in problems() and skipped; the chunks after it are still read.
TEST(Mcap, CorruptCompressedChunkIsReportedAndLaterChunksStillRead) {
  for (const McapCompression compression : {McapCompression::kZstd, McapCompression::kLz4}) {
    const std::string name(compression_name(compression));
    SCOPED_TRACE(name);
    const std::vector<uint8_t> good = chunked_sample("corrupt_" + name, 40, 10, true, compression);
    Result<McapReader> full = McapReader::parse(good);
    ASSERT_TRUE(full.ok());
    ASSERT_EQ(full->chunks().size(), 4U);
    for (const McapChunkInfo& c : full->chunks()) ASSERT_EQ(c.compression, name);
    const McapChunkInfo second = full->chunks()[1];
    const auto expect_second_skipped = [&](const std::vector<uint8_t>& bad, const std::string& why) {
      Result<McapReader> r = McapReader::parse(bad);
      ASSERT_TRUE(r.ok()) << r.error().message;
      ASSERT_EQ(r->problems().size(), 1U);
      EXPECT_EQ(r->problems()[0].rfind("chunk at byte " + std::to_string(second.offset) + ": ", 0), 0U)
          << r->problems()[0];
      if (!why.empty()) {
        EXPECT_NE(r->problems()[0].find(why), std::string::npos) << r->problems()[0];
      }
      EXPECT_EQ(r->chunks().size(), 3U);
      EXPECT_EQ(r->messages().size(), full->messages().size() - second.message_count);
      EXPECT_EQ(r->messages().back().data, full->messages().back().data);  // the chunks after it are read
      EXPECT_FALSE(r->truncated());
    };
    // Chunk content: start u64, end u64, uncompressed_size u64 at 16, uncompressed_crc u32 at 24, then the
    // compression string and the compressed records.
    const uint64_t content = second.offset + 9;
    const uint64_t records = content + 28 + 4 + name.size() + 8;
    // 1. Damaged compressed bytes: the decompressor refuses them, or they decode to other bytes and the CRC
    // catches it. Several positions, one at a time.
    for (const uint64_t at : {records + 2, records + 20, (records + second.end_offset) / 2, second.end_offset - 3}) {
      SCOPED_TRACE("flip at " + std::to_string(at));
      std::vector<uint8_t> bad = good;
      bad[at] ^= 0x5A;
      expect_second_skipped(bad, "");
    }
    // 2. The CRC field altered: decompression succeeds, the CRC of the result does not match.
    std::vector<uint8_t> crc = good;
    crc[content + 24] ^= 0x01;
    expect_second_skipped(crc, "CRC mismatch");
    // 3. uncompressed_size altered: the decompressed size disagrees.
    std::vector<uint8_t> sized = good;
    sized[content + 16] ^= 0x01;
    expect_second_skipped(sized, name);
    // 4. An unknown compression name of the same length: unsupported, skipped.
    std::vector<uint8_t> unknown = good;
    unknown[content + 32] = 'X';
    expect_second_skipped(unknown, "unsupported compression 'X");
  }
}

}  // namespace
}  // namespace cellmate::io

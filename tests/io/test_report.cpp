// tests/io/test_report.cpp — the report's data document and page (cellmate/io/report.hpp) from synthetic logs.
// The page in a real browser is the report.browser ctest (tests/report).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "cellmate/io/cdr.hpp"
#include "cellmate/io/mcap_reader.hpp"
#include "cellmate/io/mcap_writer.hpp"
#include "cellmate/io/report.hpp"

namespace cellmate::io {
namespace {

using nlohmann::json;
namespace m = msg;
namespace fs = std::filesystem;

m::Time at(double t) { return m::Time::from_ns(std::int64_t(std::llround(t * 1e9))); }

template <typename T>
std::uint16_t channel(McapWriter& w, const std::string& topic) {
  const Ros2Schema& s = schema_of<T>();
  return w.add_channel(topic, w.add_schema(s.name, "ros2msg", s.text));
}

struct Log {
  McapWriter w;
  std::map<std::uint16_t, std::uint32_t> seq;
  template <typename T>
  void put(std::uint16_t ch, double t, const T& msg) {
    const auto ns = std::uint64_t(std::llround(t * 1e9));
    ASSERT_TRUE(w.write(ch, seq[ch]++, ns, ns, serialize(msg)));
  }
};

// A 10 s log: 1 kHz joint states with one spike, task states, a scene with one moving frame at 50 Hz, events.
std::string write_log(const std::string& name) {
  const std::string path = (fs::temp_directory_path() / name).string();
  auto opened = McapWriter::open(path);
  EXPECT_TRUE(opened);
  Log log{std::move(*opened), {}};
  const auto js = channel<m::JointState>(log.w, "/arm/joint_states");
  const auto task = channel<m::TaskState>(log.w, "/cellmate/task_state");
  const auto ev = channel<m::SafetyEvent>(log.w, "/cellmate/events");
  const auto scene = channel<m::MarkerArray>(log.w, "/scene");
  const auto tf = channel<m::TFMessage>(log.w, "/tf");
  const auto info = channel<m::String>(log.w, "/cellmate/run_info");
  const auto grid = channel<m::OccupancyGrid>(log.w, "/cellmate/occupancy_grid");
  const auto panel = channel<m::String>(log.w, "/cellmate/panels");
  log.put(info, 0.0, m::String{R"({"cell":"demo","scenario":"t","seed":3,"duration_s":10})"});
  m::OccupancyGrid og;
  og.info.resolution = 0.01f;
  og.info.width = 3;
  og.info.height = 2;
  og.data = {0, 100, -1, 50, 0, 0};
  log.put(grid, 2.0, og);
  log.put(panel, 2.0, m::String{R"({"id":"place","kind":"grid_overlay","boxes":[{"x":0,"y":0,"w":0.02,"h":0.02}]})"});
  log.put(panel, 3.0, m::String{"not json"});  // ignored, not fatal
  m::MarkerArray arr;
  m::Marker k;
  k.header.frame_id = "box";
  k.type = m::Marker::kCube;
  k.scale = {0.1, 0.2, 0.3};
  arr.markers.push_back(k);
  k.header.frame_id = "world";
  arr.markers.push_back(k);
  log.put(scene, 0.0, arr);
  log.put(task, 0.0, m::TaskState{at(0.0), "pick", ""});
  log.put(task, 4.0, m::TaskState{at(4.0), "place", "pick"});
  // Text that would end the page's <script> element early if it were inlined as it is.
  log.put(ev, 5.0, m::SafetyEvent{at(5.0), "safety", "stop </script><script>window.hacked=1</script>"});
  for (int i = 0; i < 10000; ++i) {
    const double t = i * 1e-3;
    m::JointState s;
    s.header = {at(t), "arm/base"};
    s.name = {"j1"};
    s.position = {i == 6543 ? 5.0 : std::sin(t)};  // a one-sample spike the decimation must keep
    s.velocity = {0.0};
    s.effort = {0.0};
    log.put(js, t, s);
    if (i % 20 == 0) {
      m::TFMessage f;
      m::TransformStamped ts;
      ts.child_frame_id = "box";
      ts.transform.translation = {t, 0, 0};
      f.transforms.push_back(ts);
      log.put(tf, t, f);
    }
  }
  EXPECT_TRUE(log.w.close());
  return path;
}

json data_of(const std::string& path, const ReportOptions& o = {}) {
  auto r = McapReader::open(path);
  EXPECT_TRUE(r);
  auto d = report_data(*r, o);
  EXPECT_TRUE(d);
  return json::parse(*d);
}

TEST(Report, DataHasPlotsBandsReplayAndEvents) {
  const json d = data_of(write_log("report_a.mcap"));
  EXPECT_EQ(d["run"]["cell"], "demo");
  EXPECT_TRUE(d["summary"].is_null());  // no /cellmate/summary in this log
  ASSERT_EQ(d["bands"].size(), 2u);
  EXPECT_EQ(d["bands"][0]["state"], "pick");
  EXPECT_DOUBLE_EQ(d["bands"][0]["t1"].get<double>(), 4.0);
  EXPECT_EQ(d["bands"][1]["state"], "place");
  EXPECT_NEAR(d["bands"][1]["t1"].get<double>(), 9.999, 1e-9);
  ASSERT_EQ(d["plots"].size(), 1u);  // only joints: no pose, wrench or control topics in this log
  EXPECT_EQ(d["plots"][0]["id"], "arm/joints");
  ASSERT_EQ(d["events"].size(), 1u);
  // Replay: only the frame with geometry ("world" is static), at most 25 Hz over 10 s.
  ASSERT_EQ(d["replay"]["frames"].size(), 1u);
  const auto& t = d["replay"]["t"];
  EXPECT_GE(t.size(), 240u);
  EXPECT_LE(t.size(), 251u);
  const auto& p = d["replay"]["poses"];
  EXPECT_NEAR(p[100][0].get<double>(), t[100].get<double>(), 1e-3);  // x = t as logged
  EXPECT_DOUBLE_EQ(p[100][6].get<double>(), 1.0);                    // qw
  EXPECT_EQ(d["scene"].size(), 2u);
  ASSERT_EQ(d["grids"].size(), 1u);
  EXPECT_EQ(d["grids"][0]["cols"], 3);
  EXPECT_EQ(d["grids"][0]["data"][2], -1);
  ASSERT_EQ(d["panels"].size(), 1u);
  EXPECT_EQ(d["panels"][0]["panel"]["kind"], "grid_overlay");
  EXPECT_DOUBLE_EQ(d["panels"][0]["t"].get<double>(), 2.0);
}

TEST(Report, DecimationKeepsPeaksAndBoundsPoints) {
  ReportOptions o;
  o.max_points = 500;
  const json d = data_of(write_log("report_b.mcap"), o);
  const json& table = d["plots"][0]["tables"][0];
  EXPECT_LE(table["t"].size(), 500u);
  EXPECT_GE(table["t"].size(), 400u);
  double peak = -1;
  for (const auto& v : table["series"][0]["y"]) peak = std::max(peak, v.get<double>());
  EXPECT_DOUBLE_EQ(peak, 5.0);  // the one-sample spike survives 20:1 decimation
  // Times stay increasing after min/max picking.
  for (std::size_t i = 1; i < table["t"].size(); ++i) EXPECT_LT(table["t"][i - 1], table["t"][i]);
}

TEST(Report, PageInlinesDataSafely) {
  const std::string path = write_log("report_c.mcap");
  const std::string html = (fs::temp_directory_path() / "report_c.html").string();
  const Status st = write_report(path, html);
  ASSERT_TRUE(st) << st.error().message;
  std::ifstream f(html);
  const std::string page((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_EQ(page.find("{{DATA}}"), std::string::npos);
  EXPECT_EQ(page.find("{{SCRIPT}}"), std::string::npos);
  EXPECT_EQ(page.find("<script>window.hacked"), std::string::npos);  // escaped as <\/script>
  EXPECT_NE(page.find("window.hacked"), std::string::npos);          // but still there as text
  EXPECT_NE(page.find("cellmate · t"), std::string::npos);           // title from run_info
  EXPECT_GT(page.size(), 100000u);                                   // the bundled front end is inlined
  // The data element parses back as JSON (what the page does).
  const std::string open_tag = "<script id=\"cellmate-data\" type=\"application/json\">";
  const auto a = page.find(open_tag);
  ASSERT_NE(a, std::string::npos);
  const auto b = page.find("</script>", a);
  const std::string text = page.substr(a + open_tag.size(), b - a - open_tag.size());
  const json d = json::parse(text, nullptr, false);
  ASSERT_FALSE(d.is_discarded());
  EXPECT_EQ(d["events"][0]["text"], "stop </script><script>window.hacked=1</script>");
}

TEST(Report, TruncatedLogStillReports) {
  const std::string path = write_log("report_d.mcap");
  const auto size = fs::file_size(path);
  fs::resize_file(path, size / 2);
  const json d = data_of(path);
  EXPECT_TRUE(d["log"]["truncated"].get<bool>());
  ASSERT_EQ(d["plots"].size(), 1u);
  EXPECT_GT(d["plots"][0]["tables"][0]["t"].size(), 100u);
  EXPECT_LT(d["t_end"].get<double>(), 9.9);
}

TEST(Report, MissingFileIsAnError) { EXPECT_FALSE(write_report("/nonexistent/episode.mcap", "/tmp/never.html")); }

}  // namespace
}  // namespace cellmate::io

// cellmate/io/cdr.cpp — CDR (XCDR1, little endian) encoding of the ROS 2 messages in cdr.hpp.
//
// Layout rules as summarised in cdr.hpp (XCDR1 per DDS-XTypes 1.3 §7.4, CDR_LE encapsulation per
// DDSI-RTPS ch. 10, as the MCAP registry's "cdr" encoding refers to them). Offsets for alignment are
// counted from the first byte after the encapsulation header. Schema text layout: the MCAP registry,
// "Schema encodings: ros2msg". Written by hand from those descriptions.
#include "cellmate/io/cdr.hpp"

#include <bit>
#include <cstring>
#include <limits>
#include <map>
#include <set>

static_assert(std::endian::native == std::endian::little, "CdrWriter writes host order; add byte swaps for BE");

namespace cellmate::io {

// --- CdrWriter ----------------------------------------------------------------------------------------

CdrWriter::CdrWriter() {
  buf_.reserve(256);
  buf_.insert(buf_.end(), {0x00, 0x01, 0x00, 0x00});  // CDR_LE, options 0
}

void CdrWriter::put(const void* p, std::size_t n) {
  const std::size_t rel = buf_.size() - 4;
  const std::size_t pad = (n - rel % n) % n;
  buf_.insert(buf_.end(), pad, uint8_t{0});
  const auto* b = static_cast<const uint8_t*>(p);
  buf_.insert(buf_.end(), b, b + n);
}

void CdrWriter::str(std::string_view s) {
  u32(static_cast<uint32_t>(s.size() + 1));
  buf_.insert(buf_.end(), s.begin(), s.end());
  buf_.push_back(0);
}

void CdrWriter::bytes(std::span<const uint8_t> b) {
  u32(static_cast<uint32_t>(b.size()));
  buf_.insert(buf_.end(), b.begin(), b.end());
}

void CdrWriter::f64_seq(std::span<const double> v) {
  u32(static_cast<uint32_t>(v.size()));
  for (double x : v) f64(x);
}

void CdrWriter::str_seq(std::span<const std::string> v) {
  u32(static_cast<uint32_t>(v.size()));
  for (const std::string& s : v) str(s);
}

// --- CdrReader ----------------------------------------------------------------------------------------

CdrReader::CdrReader(std::span<const uint8_t> data) : d_(data) {
  if (d_.size() < 4) {
    fail("shorter than the encapsulation header");
  } else if (d_[0] != 0x00 || d_[1] != 0x01) {
    fail("encapsulation is not CDR_LE (00 01)");
  }
}

void CdrReader::fail(std::string msg) {
  if (ok_) error_ = std::move(msg);
  ok_ = false;
}

bool CdrReader::get(void* p, std::size_t n) {
  if (!ok_) {
    std::memset(p, 0, n);
    return false;
  }
  const std::size_t rel = pos_ - 4;
  const std::size_t at = pos_ + (n - rel % n) % n;
  if (at + n > d_.size()) {
    fail("truncated at byte " + std::to_string(pos_));
    std::memset(p, 0, n);
    return false;
  }
  std::memcpy(p, d_.data() + at, n);
  pos_ = at + n;
  return true;
}

uint8_t CdrReader::u8() {
  uint8_t v = 0;
  get(&v, 1);
  return v;
}
uint16_t CdrReader::u16() {
  uint16_t v = 0;
  get(&v, 2);
  return v;
}
uint32_t CdrReader::u32() {
  uint32_t v = 0;
  get(&v, 4);
  return v;
}
int32_t CdrReader::i32() {
  int32_t v = 0;
  get(&v, 4);
  return v;
}
uint64_t CdrReader::u64() {
  uint64_t v = 0;
  get(&v, 8);
  return v;
}
float CdrReader::f32() {
  float v = 0;
  get(&v, 4);
  return v;
}
double CdrReader::f64() {
  double v = 0;
  get(&v, 8);
  return v;
}

uint32_t CdrReader::seq_len(std::size_t min_elem_size) {
  const uint32_t n = u32();
  if (ok_ && min_elem_size > 0 && (d_.size() - pos_) / min_elem_size < n) {
    fail("sequence of " + std::to_string(n) + " elements does not fit");
    return 0;
  }
  return ok_ ? n : 0;
}

std::string CdrReader::str() {
  const uint32_t n = seq_len(1);
  if (!ok_) return {};
  if (n == 0) return {};  // tolerated (some writers emit 0 for ""), though ROS writes 1 + NUL
  if (d_[pos_ + n - 1] != 0) {
    fail("string is not NUL-terminated");
    return {};
  }
  std::string s(reinterpret_cast<const char*>(d_.data() + pos_), n - 1);
  pos_ += n;
  return s;
}

std::vector<uint8_t> CdrReader::bytes() {
  const uint32_t n = seq_len(1);
  if (!ok_) return {};
  std::vector<uint8_t> v(d_.begin() + static_cast<std::ptrdiff_t>(pos_),
                         d_.begin() + static_cast<std::ptrdiff_t>(pos_ + n));
  pos_ += n;
  return v;
}

std::vector<double> CdrReader::f64_seq() {
  const uint32_t n = seq_len(8);
  std::vector<double> v(n);
  for (double& x : v) x = f64();
  return v;
}

std::vector<std::string> CdrReader::str_seq() {
  const uint32_t n = seq_len(5);  // a string is at least a uint32 length and a NUL
  std::vector<std::string> v(n);
  for (std::string& s : v) s = str();
  return v;
}

// --- schema text -------------------------------------------------------------------------------------
namespace {

struct Def {
  const char* text;
  std::vector<std::string> deps;  // direct dependencies, "pkg/Type"
};

// The .msg definitions (field lines only; comments of the upstream files left out). Nested types are
// written fully qualified so that a parser needs no package-relative lookup.
const std::map<std::string, Def>& defs() {
  static const std::map<std::string, Def> d = {
      {"builtin_interfaces/Time", {"int32 sec\nuint32 nanosec\n", {}}},
      {"std_msgs/Header", {"builtin_interfaces/Time stamp\nstring frame_id\n", {"builtin_interfaces/Time"}}},
      {"std_msgs/String", {"string data\n", {}}},
      {"geometry_msgs/Vector3", {"float64 x\nfloat64 y\nfloat64 z\n", {}}},
      {"geometry_msgs/Point", {"float64 x\nfloat64 y\nfloat64 z\n", {}}},
      {"geometry_msgs/Quaternion", {"float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n", {}}},
      {"geometry_msgs/Pose",
       {"geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
        {"geometry_msgs/Point", "geometry_msgs/Quaternion"}}},
      {"geometry_msgs/Wrench",
       {"geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n", {"geometry_msgs/Vector3"}}},
      {"geometry_msgs/Transform",
       {"geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
        {"geometry_msgs/Vector3", "geometry_msgs/Quaternion"}}},
      {"geometry_msgs/WrenchStamped",
       {"std_msgs/Header header\ngeometry_msgs/Wrench wrench\n", {"std_msgs/Header", "geometry_msgs/Wrench"}}},
      {"geometry_msgs/PoseStamped",
       {"std_msgs/Header header\ngeometry_msgs/Pose pose\n", {"std_msgs/Header", "geometry_msgs/Pose"}}},
      {"geometry_msgs/TransformStamped",
       {"std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
        {"std_msgs/Header", "geometry_msgs/Transform"}}},
      {"tf2_msgs/TFMessage", {"geometry_msgs/TransformStamped[] transforms\n", {"geometry_msgs/TransformStamped"}}},
      {"sensor_msgs/JointState",
       {"std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        {"std_msgs/Header"}}},
      {"sensor_msgs/Image",
       {"std_msgs/Header header\n\nuint32 height\nuint32 width\n\nstring encoding\n\nuint8 is_bigendian\nuint32 "
        "step\n\nuint8[] data\n",
        {"std_msgs/Header"}}},
      {"nav_msgs/MapMetaData",
       {"builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\ngeometry_msgs/Pose "
        "origin\n",
        {"builtin_interfaces/Time", "geometry_msgs/Pose"}}},
      {"nav_msgs/OccupancyGrid",
       {"std_msgs/Header header\nnav_msgs/MapMetaData info\nint8[] data\n",
        {"std_msgs/Header", "nav_msgs/MapMetaData"}}},
      {"builtin_interfaces/Duration", {"int32 sec\nuint32 nanosec\n", {}}},
      {"std_msgs/ColorRGBA", {"float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n", {}}},
      {"sensor_msgs/CompressedImage", {"std_msgs/Header header\nstring format\nuint8[] data\n", {"std_msgs/Header"}}},
      {"visualization_msgs/UVCoordinate", {"float32 u\nfloat32 v\n", {}}},
      {"visualization_msgs/MeshFile", {"string filename\nuint8[] data\n", {}}},
      {"visualization_msgs/Marker",
       {"int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\n"
        "int32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\n"
        "int32 TRIANGLE_LIST=11\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n"
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\n"
        "geometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\n"
        "bool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\n"
        "sensor_msgs/CompressedImage texture\nvisualization_msgs/UVCoordinate[] uv_coordinates\nstring text\n"
        "string mesh_resource\nvisualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials\n",
        {"std_msgs/Header", "geometry_msgs/Pose", "geometry_msgs/Vector3", "std_msgs/ColorRGBA",
         "builtin_interfaces/Duration", "geometry_msgs/Point", "sensor_msgs/CompressedImage",
         "visualization_msgs/UVCoordinate", "visualization_msgs/MeshFile"}}},
      {"visualization_msgs/MarkerArray", {"visualization_msgs/Marker[] markers\n", {"visualization_msgs/Marker"}}},
      {"sensor_msgs/RegionOfInterest",
       {"uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n", {}}},
      {"sensor_msgs/CameraInfo",
       {"std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\n"
        "float64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\n"
        "sensor_msgs/RegionOfInterest roi\n",
        {"std_msgs/Header", "sensor_msgs/RegionOfInterest"}}},
      {"rcl_interfaces/Log",
       {"byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\n"
        "builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\nstring file\nstring function\n"
        "uint32 line\n",
        {"builtin_interfaces/Time"}}},
      {"rosgraph_msgs/Clock", {"builtin_interfaces/Time clock\n", {"builtin_interfaces/Time"}}},
      {"cellmate_msgs/ControlState",
       {"std_msgs/Header header\nfloat64[] stiffness\nfloat64[] damping\nfloat64 separation\n"
        "float64 protective_distance\nfloat64 speed_scale\nfloat64 separation_true\nfloat64 warning_distance\n",
        {"std_msgs/Header"}}},
      {"cellmate_msgs/TaskState",
       {"builtin_interfaces/Time stamp\nstring state\nstring previous\n", {"builtin_interfaces/Time"}}},
      {"cellmate_msgs/SafetyEvent",
       {"builtin_interfaces/Time stamp\nstring kind\nstring text\n", {"builtin_interfaces/Time"}}},
      {"cellmate_msgs/Metric",
       {"builtin_interfaces/Time stamp\nstring name\nfloat64 value\nstring unit\n", {"builtin_interfaces/Time"}}},
  };
  return d;
}

void collect(const std::string& type, std::vector<std::string>& order, std::set<std::string>& seen) {
  for (const std::string& dep : defs().at(type).deps) {
    if (!seen.insert(dep).second) continue;
    order.push_back(dep);
    collect(dep, order, seen);
  }
}

// "pkg/Type" -> {"pkg/msg/Type", text + "====...\nMSG: dep\n" + dep text for every transitive dependency}.
Ros2Schema make_schema(const std::string& type) {
  std::vector<std::string> order;
  std::set<std::string> seen{type};
  collect(type, order, seen);
  std::string text = defs().at(type).text;
  for (const std::string& dep : order) {
    text += std::string(80, '=') + "\nMSG: " + dep + "\n" + defs().at(dep).text;
  }
  const auto slash = type.find('/');
  return {type.substr(0, slash) + "/msg" + type.substr(slash), text};
}

}  // namespace

std::vector<std::pair<std::string, std::string>> cellmate_msg_definitions() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [type, def] : defs())
    if (type.rfind("cellmate_msgs/", 0) == 0) out.emplace_back(type.substr(type.find('/') + 1), def.text);
  return out;
}

msg::Time msg::Time::from_ns(int64_t ns) {
  int64_t s = ns / 1'000'000'000;
  int64_t r = ns % 1'000'000'000;
  if (r < 0) {
    r += 1'000'000'000;
    --s;
  }
  return {static_cast<int32_t>(s), static_cast<uint32_t>(r)};
}

// --- per-type encode / decode -------------------------------------------------------------------------
namespace {

void wr(CdrWriter& w, const msg::Vector3& v) {
  w.f64(v.x);
  w.f64(v.y);
  w.f64(v.z);
}
void rd(CdrReader& r, msg::Vector3& v) {
  v.x = r.f64();
  v.y = r.f64();
  v.z = r.f64();
}
void wr(CdrWriter& w, const msg::Point& v) {
  w.f64(v.x);
  w.f64(v.y);
  w.f64(v.z);
}
void rd(CdrReader& r, msg::Point& v) {
  v.x = r.f64();
  v.y = r.f64();
  v.z = r.f64();
}
void wr(CdrWriter& w, const msg::Quaternion& q) {
  w.f64(q.x);
  w.f64(q.y);
  w.f64(q.z);
  w.f64(q.w);
}
void rd(CdrReader& r, msg::Quaternion& q) {
  q.x = r.f64();
  q.y = r.f64();
  q.z = r.f64();
  q.w = r.f64();
}
void wr(CdrWriter& w, const msg::Pose& p) {
  wr(w, p.position);
  wr(w, p.orientation);
}
void rd(CdrReader& r, msg::Pose& p) {
  rd(r, p.position);
  rd(r, p.orientation);
}

}  // namespace

#define CELLMATE_CDR_COMMON(T, ROSNAME)               \
  const Ros2Schema& ros2_schema(const msg::T*) {      \
    static const Ros2Schema s = make_schema(ROSNAME); \
    return s;                                         \
  }                                                   \
  std::vector<uint8_t> serialize(const msg::T& m) {   \
    CdrWriter w;                                      \
    write_cdr(w, m);                                  \
    return std::move(w).data();                       \
  }

CELLMATE_CDR_COMMON(Time, "builtin_interfaces/Time")
CELLMATE_CDR_COMMON(Header, "std_msgs/Header")
CELLMATE_CDR_COMMON(JointState, "sensor_msgs/JointState")
CELLMATE_CDR_COMMON(WrenchStamped, "geometry_msgs/WrenchStamped")
CELLMATE_CDR_COMMON(PoseStamped, "geometry_msgs/PoseStamped")
CELLMATE_CDR_COMMON(TransformStamped, "geometry_msgs/TransformStamped")
CELLMATE_CDR_COMMON(TFMessage, "tf2_msgs/TFMessage")
CELLMATE_CDR_COMMON(Image, "sensor_msgs/Image")
CELLMATE_CDR_COMMON(OccupancyGrid, "nav_msgs/OccupancyGrid")
CELLMATE_CDR_COMMON(String, "std_msgs/String")
CELLMATE_CDR_COMMON(TaskState, "cellmate_msgs/TaskState")
CELLMATE_CDR_COMMON(SafetyEvent, "cellmate_msgs/SafetyEvent")
CELLMATE_CDR_COMMON(Metric, "cellmate_msgs/Metric")
CELLMATE_CDR_COMMON(Marker, "visualization_msgs/Marker")
CELLMATE_CDR_COMMON(MarkerArray, "visualization_msgs/MarkerArray")
CELLMATE_CDR_COMMON(ControlState, "cellmate_msgs/ControlState")
CELLMATE_CDR_COMMON(CameraInfo, "sensor_msgs/CameraInfo")
CELLMATE_CDR_COMMON(Log, "rcl_interfaces/Log")
CELLMATE_CDR_COMMON(Clock, "rosgraph_msgs/Clock")
#undef CELLMATE_CDR_COMMON

void write_cdr(CdrWriter& w, const msg::Time& m) {
  w.i32(m.sec);
  w.u32(m.nanosec);
}
void read_cdr(CdrReader& r, msg::Time& m) {
  m.sec = r.i32();
  m.nanosec = r.u32();
}
void write_cdr(CdrWriter& w, const msg::Header& m) {
  write_cdr(w, m.stamp);
  w.str(m.frame_id);
}
void read_cdr(CdrReader& r, msg::Header& m) {
  read_cdr(r, m.stamp);
  m.frame_id = r.str();
}
void write_cdr(CdrWriter& w, const msg::JointState& m) {
  write_cdr(w, m.header);
  w.str_seq(m.name);
  w.f64_seq(m.position);
  w.f64_seq(m.velocity);
  w.f64_seq(m.effort);
}
void read_cdr(CdrReader& r, msg::JointState& m) {
  read_cdr(r, m.header);
  m.name = r.str_seq();
  m.position = r.f64_seq();
  m.velocity = r.f64_seq();
  m.effort = r.f64_seq();
}
void write_cdr(CdrWriter& w, const msg::WrenchStamped& m) {
  write_cdr(w, m.header);
  wr(w, m.wrench.force);
  wr(w, m.wrench.torque);
}
void read_cdr(CdrReader& r, msg::WrenchStamped& m) {
  read_cdr(r, m.header);
  rd(r, m.wrench.force);
  rd(r, m.wrench.torque);
}
void write_cdr(CdrWriter& w, const msg::PoseStamped& m) {
  write_cdr(w, m.header);
  wr(w, m.pose);
}
void read_cdr(CdrReader& r, msg::PoseStamped& m) {
  read_cdr(r, m.header);
  rd(r, m.pose);
}
void write_cdr(CdrWriter& w, const msg::TransformStamped& m) {
  write_cdr(w, m.header);
  w.str(m.child_frame_id);
  wr(w, m.transform.translation);
  wr(w, m.transform.rotation);
}
void read_cdr(CdrReader& r, msg::TransformStamped& m) {
  read_cdr(r, m.header);
  m.child_frame_id = r.str();
  rd(r, m.transform.translation);
  rd(r, m.transform.rotation);
}
void write_cdr(CdrWriter& w, const msg::TFMessage& m) {
  w.u32(static_cast<uint32_t>(m.transforms.size()));
  for (const msg::TransformStamped& t : m.transforms) write_cdr(w, t);
}
void read_cdr(CdrReader& r, msg::TFMessage& m) {
  const uint32_t n = r.seq_len(8 + 5 + 5 + 7 * 8);
  m.transforms.resize(n);
  for (msg::TransformStamped& t : m.transforms) read_cdr(r, t);
}
void write_cdr(CdrWriter& w, const msg::Image& m) {
  write_cdr(w, m.header);
  w.u32(m.height);
  w.u32(m.width);
  w.str(m.encoding);
  w.u8(m.is_bigendian);
  w.u32(m.step);
  w.bytes(m.data);
}
void read_cdr(CdrReader& r, msg::Image& m) {
  read_cdr(r, m.header);
  m.height = r.u32();
  m.width = r.u32();
  m.encoding = r.str();
  m.is_bigendian = r.u8();
  m.step = r.u32();
  m.data = r.bytes();
}
void write_cdr(CdrWriter& w, const msg::OccupancyGrid& m) {
  write_cdr(w, m.header);
  write_cdr(w, m.info.map_load_time);
  w.f32(m.info.resolution);
  w.u32(m.info.width);
  w.u32(m.info.height);
  wr(w, m.info.origin);
  w.u32(static_cast<uint32_t>(m.data.size()));
  for (int8_t v : m.data) w.i8(v);
}
void read_cdr(CdrReader& r, msg::OccupancyGrid& m) {
  read_cdr(r, m.header);
  read_cdr(r, m.info.map_load_time);
  m.info.resolution = r.f32();
  m.info.width = r.u32();
  m.info.height = r.u32();
  rd(r, m.info.origin);
  const uint32_t n = r.seq_len(1);
  m.data.resize(n);
  for (int8_t& v : m.data) v = r.i8();
}
void write_cdr(CdrWriter& w, const msg::String& m) { w.str(m.data); }
void read_cdr(CdrReader& r, msg::String& m) { m.data = r.str(); }
void write_cdr(CdrWriter& w, const msg::TaskState& m) {
  write_cdr(w, m.stamp);
  w.str(m.state);
  w.str(m.previous);
}
void read_cdr(CdrReader& r, msg::TaskState& m) {
  read_cdr(r, m.stamp);
  m.state = r.str();
  m.previous = r.str();
}
void write_cdr(CdrWriter& w, const msg::SafetyEvent& m) {
  write_cdr(w, m.stamp);
  w.str(m.kind);
  w.str(m.text);
}
void read_cdr(CdrReader& r, msg::SafetyEvent& m) {
  read_cdr(r, m.stamp);
  m.kind = r.str();
  m.text = r.str();
}
void write_cdr(CdrWriter& w, const msg::Metric& m) {
  write_cdr(w, m.stamp);
  w.str(m.name);
  w.f64(m.value);
  w.str(m.unit);
}
void read_cdr(CdrReader& r, msg::Metric& m) {
  read_cdr(r, m.stamp);
  m.name = r.str();
  m.value = r.f64();
  m.unit = r.str();
}

namespace {
void wr(CdrWriter& w, const msg::ColorRGBA& c) {
  w.f32(c.r);
  w.f32(c.g);
  w.f32(c.b);
  w.f32(c.a);
}
void rd(CdrReader& r, msg::ColorRGBA& c) {
  c.r = r.f32();
  c.g = r.f32();
  c.b = r.f32();
  c.a = r.f32();
}
}  // namespace

void write_cdr(CdrWriter& w, const msg::Marker& m) {
  write_cdr(w, m.header);
  w.str(m.ns);
  w.i32(m.id);
  w.i32(m.type);
  w.i32(m.action);
  wr(w, m.pose);
  wr(w, m.scale);
  wr(w, m.color);
  w.i32(m.lifetime.sec);
  w.u32(m.lifetime.nanosec);
  w.u8(m.frame_locked ? 1 : 0);
  w.u32(static_cast<uint32_t>(m.points.size()));
  for (const msg::Point& p : m.points) wr(w, p);
  w.u32(static_cast<uint32_t>(m.colors.size()));
  for (const msg::ColorRGBA& c : m.colors) wr(w, c);
  w.str(m.texture_resource);
  write_cdr(w, m.texture.header);
  w.str(m.texture.format);
  w.bytes(m.texture.data);
  w.u32(static_cast<uint32_t>(m.uv_coordinates.size()));
  for (const msg::UVCoordinate& uv : m.uv_coordinates) {
    w.f32(uv.u);
    w.f32(uv.v);
  }
  w.str(m.text);
  w.str(m.mesh_resource);
  w.str(m.mesh_file.filename);
  w.bytes(m.mesh_file.data);
  w.u8(m.mesh_use_embedded_materials ? 1 : 0);
}
void read_cdr(CdrReader& r, msg::Marker& m) {
  read_cdr(r, m.header);
  m.ns = r.str();
  m.id = r.i32();
  m.type = r.i32();
  m.action = r.i32();
  rd(r, m.pose);
  rd(r, m.scale);
  rd(r, m.color);
  m.lifetime.sec = r.i32();
  m.lifetime.nanosec = r.u32();
  m.frame_locked = r.u8() != 0;
  m.points.resize(r.seq_len(24));
  for (msg::Point& p : m.points) rd(r, p);
  m.colors.resize(r.seq_len(16));
  for (msg::ColorRGBA& c : m.colors) rd(r, c);
  m.texture_resource = r.str();
  read_cdr(r, m.texture.header);
  m.texture.format = r.str();
  m.texture.data = r.bytes();
  m.uv_coordinates.resize(r.seq_len(8));
  for (msg::UVCoordinate& uv : m.uv_coordinates) {
    uv.u = r.f32();
    uv.v = r.f32();
  }
  m.text = r.str();
  m.mesh_resource = r.str();
  m.mesh_file.filename = r.str();
  m.mesh_file.data = r.bytes();
  m.mesh_use_embedded_materials = r.u8() != 0;
}
void write_cdr(CdrWriter& w, const msg::MarkerArray& m) {
  w.u32(static_cast<uint32_t>(m.markers.size()));
  for (const msg::Marker& k : m.markers) write_cdr(w, k);
}
void read_cdr(CdrReader& r, msg::MarkerArray& m) {
  // A Marker is at least ~190 bytes (header, pose, scale, empty sequences and strings).
  m.markers.resize(r.seq_len(150));
  for (msg::Marker& k : m.markers) read_cdr(r, k);
}
void write_cdr(CdrWriter& w, const msg::ControlState& m) {
  write_cdr(w, m.header);
  w.f64_seq(m.stiffness);
  w.f64_seq(m.damping);
  w.f64(m.separation);
  w.f64(m.protective_distance);
  w.f64(m.speed_scale);
  w.f64(m.separation_true);
  w.f64(m.warning_distance);
}
void write_cdr(CdrWriter& w, const msg::CameraInfo& m) {
  write_cdr(w, m.header);
  w.u32(m.height);
  w.u32(m.width);
  w.str(m.distortion_model);
  w.f64_seq(m.d);
  for (double v : m.k) w.f64(v);
  for (double v : m.r) w.f64(v);
  for (double v : m.p) w.f64(v);
  w.u32(m.binning_x);
  w.u32(m.binning_y);
  w.u32(m.roi.x_offset);
  w.u32(m.roi.y_offset);
  w.u32(m.roi.height);
  w.u32(m.roi.width);
  w.u8(m.roi.do_rectify ? 1 : 0);
}
void read_cdr(CdrReader& r, msg::CameraInfo& m) {
  read_cdr(r, m.header);
  m.height = r.u32();
  m.width = r.u32();
  m.distortion_model = r.str();
  m.d = r.f64_seq();
  for (double& v : m.k) v = r.f64();
  for (double& v : m.r) v = r.f64();
  for (double& v : m.p) v = r.f64();
  m.binning_x = r.u32();
  m.binning_y = r.u32();
  m.roi.x_offset = r.u32();
  m.roi.y_offset = r.u32();
  m.roi.height = r.u32();
  m.roi.width = r.u32();
  m.roi.do_rectify = r.u8() != 0;
}
void write_cdr(CdrWriter& w, const msg::Log& m) {
  write_cdr(w, m.stamp);
  w.u8(m.level);
  w.str(m.name);
  w.str(m.msg);
  w.str(m.file);
  w.str(m.function);
  w.u32(m.line);
}
void read_cdr(CdrReader& r, msg::Log& m) {
  read_cdr(r, m.stamp);
  m.level = r.u8();
  m.name = r.str();
  m.msg = r.str();
  m.file = r.str();
  m.function = r.str();
  m.line = r.u32();
}
void write_cdr(CdrWriter& w, const msg::Clock& m) { write_cdr(w, m.clock); }
void read_cdr(CdrReader& r, msg::Clock& m) { read_cdr(r, m.clock); }
void read_cdr(CdrReader& r, msg::ControlState& m) {
  read_cdr(r, m.header);
  m.stiffness = r.f64_seq();
  m.damping = r.f64_seq();
  m.separation = r.f64();
  m.protective_distance = r.f64();
  m.speed_scale = r.f64();
  m.separation_true = r.f64();
  m.warning_distance = r.remaining() >= 8 ? r.f64() : std::numeric_limits<double>::quiet_NaN();  // older logs: none
}

}  // namespace cellmate::io

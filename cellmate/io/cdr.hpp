// cellmate/io/cdr.hpp — ROS 2 messages as CDR bytes (XCDR1, little endian) and their ros2msg schema text.
//
// Why: episode logs are MCAP files with the "ros2" profile, so that Foxglove / ros2 bag tools read them
// without any cellmate code. The MCAP registry (https://mcap.dev/spec/registry, "Message encodings: cdr")
// defines a ROS 2 message as an XCDR1 or XCDR2 stream with the RTPS SerializedPayload framing, pointing to
// DDS-XTypes 1.3 §7.4 "Data Representation" and DDSI-RTPS chapter 10 "Serialized Payload Representation".
// We write plain XCDR1, little endian, which is what rmw (Fast-DDS, Cyclone) puts on the wire by default:
//   * a 4-byte encapsulation header 00 01 00 00 (representation identifier CDR_LE = 0x0001, options 0);
//   * then the fields in declaration order; a primitive of size n (1, 2, 4, 8) starts at an offset that
//     is a multiple of n counted from the byte after the encapsulation header (XCDR1 keeps 8-byte
//     alignment for 64-bit types, unlike XCDR2's 4);
//   * string: uint32 length including the trailing NUL, the bytes, the NUL;
//   * sequence<T> (T[] in .msg): uint32 element count, then the elements; T[N]: just the N elements;
//   * nested messages: their fields inline, no padding of their own beyond the primitives' alignment.
// Units are those of the ROS message definitions (s + ns stamps, m, rad, N, N·m, ...).
//
// The schema text of each type is what rosbag2 stores in an MCAP Schema record (encoding "ros2msg"): the
// type's .msg text, then for every type it uses, a line of 80 '=', a line "MSG: pkg/Type" and that
// type's text (see https://mcap.dev/spec/registry "ros2msg").
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cellmate/core/result.hpp"

namespace cellmate::io {

// --- a writer and a reader of CDR primitives --------------------------------------------------------

/// Appends CDR-encoded values to a byte buffer; the encapsulation header is written by the constructor.
class CdrWriter {
 public:
  CdrWriter();
  void u8(uint8_t v) { buf_.push_back(v); }
  void i8(int8_t v) { buf_.push_back(static_cast<uint8_t>(v)); }
  void u16(uint16_t v) { put(&v, 2); }
  void u32(uint32_t v) { put(&v, 4); }
  void i32(int32_t v) { put(&v, 4); }
  void u64(uint64_t v) { put(&v, 8); }
  void f32(float v) { put(&v, 4); }
  void f64(double v) { put(&v, 8); }
  void str(std::string_view s);
  void bytes(std::span<const uint8_t> b);  ///< uint8[] (count + bytes)
  void f64_seq(std::span<const double> v);
  void str_seq(std::span<const std::string> v);

  const std::vector<uint8_t>& data() const& { return buf_; }
  std::vector<uint8_t> data() && { return std::move(buf_); }

 private:
  void put(const void* p, std::size_t n);  // aligns to n, then appends n little-endian bytes
  std::vector<uint8_t> buf_;
};

/// Reads CDR values back; every read checks bounds. After the first failure `ok()` is false and all
/// further reads return zero / empty, so a caller checks once at the end.
class CdrReader {
 public:
  explicit CdrReader(std::span<const uint8_t> data);  // checks the encapsulation header (CDR_LE only)
  bool ok() const noexcept { return ok_; }
  const std::string& error() const noexcept { return error_; }
  uint8_t u8();
  int8_t i8() { return static_cast<int8_t>(u8()); }
  uint16_t u16();
  uint32_t u32();
  int32_t i32();
  uint64_t u64();
  float f32();
  double f64();
  std::string str();
  std::vector<uint8_t> bytes();
  std::vector<double> f64_seq();
  std::vector<std::string> str_seq();
  /// Reads a sequence length and checks that `count * min_elem_size` bytes can still follow.
  uint32_t seq_len(std::size_t min_elem_size);
  /// Bytes left after the current position (a field appended to a message type is read only when present).
  std::size_t remaining() const noexcept { return pos_ < d_.size() ? d_.size() - pos_ : 0; }

 private:
  bool get(void* p, std::size_t n);
  void fail(std::string msg);
  std::span<const uint8_t> d_;
  std::size_t pos_ = 4;  // absolute offset in d_; alignment is relative to 4 (after the header)
  bool ok_ = true;
  std::string error_;
};

// --- ROS 2 message types (the fields of the .msg files, same names) ---------------------------------
namespace msg {

struct Time {  // builtin_interfaces/Time
  int32_t sec = 0;
  uint32_t nanosec = 0;
  static Time from_ns(int64_t ns);
  int64_t to_ns() const { return int64_t{sec} * 1'000'000'000 + nanosec; }
};
struct Header {  // std_msgs/Header
  Time stamp;
  std::string frame_id;
};
struct Vector3 {  // geometry_msgs/Vector3
  double x = 0, y = 0, z = 0;
};
struct Point {  // geometry_msgs/Point
  double x = 0, y = 0, z = 0;
};
struct Quaternion {  // geometry_msgs/Quaternion (ROS default is the identity)
  double x = 0, y = 0, z = 0, w = 1;
};
struct Pose {  // geometry_msgs/Pose
  Point position;
  Quaternion orientation;
};
struct Wrench {  // geometry_msgs/Wrench: N, N·m
  Vector3 force, torque;
};
struct Transform {  // geometry_msgs/Transform
  Vector3 translation;
  Quaternion rotation;
};
struct JointState {  // sensor_msgs/JointState: rad or m, rad/s or m/s, N·m or N
  Header header;
  std::vector<std::string> name;
  std::vector<double> position, velocity, effort;
};
struct WrenchStamped {  // geometry_msgs/WrenchStamped
  Header header;
  Wrench wrench;
};
struct PoseStamped {  // geometry_msgs/PoseStamped
  Header header;
  Pose pose;
};
struct TransformStamped {  // geometry_msgs/TransformStamped
  Header header;
  std::string child_frame_id;
  Transform transform;
};
struct TFMessage {  // tf2_msgs/TFMessage
  std::vector<TransformStamped> transforms;
};
struct Image {  // sensor_msgs/Image
  Header header;
  uint32_t height = 0, width = 0;
  std::string encoding;  // "rgb8", "mono8", "32FC1", ...
  uint8_t is_bigendian = 0;
  uint32_t step = 0;  // bytes per row
  std::vector<uint8_t> data;
};
struct MapMetaData {  // nav_msgs/MapMetaData
  Time map_load_time;
  float resolution = 0;  // m/cell
  uint32_t width = 0, height = 0;
  Pose origin;
};
struct OccupancyGrid {  // nav_msgs/OccupancyGrid: data in [0, 100], -1 unknown, row-major from origin
  Header header;
  MapMetaData info;
  std::vector<int8_t> data;
};
struct String {  // std_msgs/String
  std::string data;
};
struct TaskState {  // cellmate_msgs/TaskState: a state machine's transition
  Time stamp;
  std::string state, previous;
};
struct SafetyEvent {  // cellmate_msgs/SafetyEvent: kind e.g. "protective_stop", text for a person
  Time stamp;
  std::string kind, text;
};
struct Metric {  // cellmate_msgs/Metric: one named scalar, unit as text ("s", "m", "N", "")
  Time stamp;
  std::string name;
  double value = 0;
  std::string unit;
};

struct Duration {  // builtin_interfaces/Duration
  int32_t sec = 0;
  uint32_t nanosec = 0;
};
struct ColorRGBA {  // std_msgs/ColorRGBA, 0…1
  float r = 0, g = 0, b = 0, a = 1;
};
struct CompressedImage {  // sensor_msgs/CompressedImage
  Header header;
  std::string format;
  std::vector<uint8_t> data;
};
struct UVCoordinate {  // visualization_msgs/UVCoordinate
  float u = 0, v = 0;
};
struct MeshFile {  // visualization_msgs/MeshFile
  std::string filename;
  std::vector<uint8_t> data;
};
struct Marker {  // visualization_msgs/Marker (ROS 2 Humble and later: with texture and mesh_file fields)
  enum Type : int32_t {
    kArrow = 0,
    kCube = 1,
    kSphere = 2,
    kCylinder = 3,
    kLineStrip = 4,
    kLineList = 5,
    kCubeList = 6,
    kSphereList = 7,
    kPoints = 8,
    kTextViewFacing = 9,
    kMeshResource = 10,
    kTriangleList = 11,
  };
  Header header;
  std::string ns;
  int32_t id = 0, type = 0, action = 0;  // action 0 = ADD
  Pose pose;
  Vector3 scale;
  ColorRGBA color;
  Duration lifetime;  // 0 = forever
  bool frame_locked = false;
  std::vector<Point> points;
  std::vector<ColorRGBA> colors;
  std::string texture_resource;
  CompressedImage texture;
  std::vector<UVCoordinate> uv_coordinates;
  std::string text;
  std::string mesh_resource;
  MeshFile mesh_file;
  bool mesh_use_embedded_materials = false;
};
struct MarkerArray {  // visualization_msgs/MarkerArray
  std::vector<Marker> markers;
};
struct RegionOfInterest {  // sensor_msgs/RegionOfInterest
  uint32_t x_offset = 0, y_offset = 0, height = 0, width = 0;
  bool do_rectify = false;
};
struct CameraInfo {  // sensor_msgs/CameraInfo: pixel centres at integer coordinates (OpenCV / ROS convention)
  Header header;
  uint32_t height = 0, width = 0;
  std::string distortion_model;  // "plumb_bob": d = [k1 k2 t1 t2 k3]
  std::vector<double> d;
  double k[9] = {};   // row-major camera matrix [fx 0 cx; 0 fy cy; 0 0 1]
  double r[9] = {};   // rectification rotation (identity for a monocular camera)
  double p[12] = {};  // projection [fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0]
  uint32_t binning_x = 0, binning_y = 0;
  RegionOfInterest roi;
};
struct Log {  // rcl_interfaces/Log: what /rosout carries
  static constexpr uint8_t kDebug = 10, kInfo = 20, kWarn = 30, kError = 40, kFatal = 50;
  Time stamp;
  uint8_t level = kInfo;
  std::string name, msg, file, function;
  uint32_t line = 0;
};
struct Clock {  // rosgraph_msgs/Clock: /clock, the simulated time
  Time clock;
};
struct ControlState {  // cellmate_msgs/ControlState: what a cell's controller does for one robot
  Header header;
  std::vector<double> stiffness;   // 6 (N/m ×3, N·m/rad ×3) diagonal in world axes, or empty
  std::vector<double> damping;     // 6, or empty
  double separation = 0;           // m, the cell's own measure (NaN: none)
  double protective_distance = 0;  // m (NaN: none)
  double speed_scale = 0;          // 0…1 (NaN: none)
  double separation_true = 0;      // m, ground truth from the simulator (NaN: no co-worker)
  double warning_distance = 0;     // m, νS: below it the speed is reduced (NaN: none; logs before 2026-12-25 lack it)
};

}  // namespace msg

/// A message type's name as stored in MCAP Schema.name ("sensor_msgs/msg/JointState") and its
/// ros2msg schema text (with dependencies).
struct Ros2Schema {
  std::string name;
  std::string text;
};

// One overload per type: schema, serialize, deserialize.
#define CELLMATE_CDR_TYPE(T)                       \
  const Ros2Schema& ros2_schema(const msg::T*);    \
  std::vector<uint8_t> serialize(const msg::T& m); \
  void write_cdr(CdrWriter& w, const msg::T& m);   \
  void read_cdr(CdrReader& r, msg::T& m);
CELLMATE_CDR_TYPE(Time)
CELLMATE_CDR_TYPE(Header)
CELLMATE_CDR_TYPE(JointState)
CELLMATE_CDR_TYPE(WrenchStamped)
CELLMATE_CDR_TYPE(PoseStamped)
CELLMATE_CDR_TYPE(TransformStamped)
CELLMATE_CDR_TYPE(TFMessage)
CELLMATE_CDR_TYPE(Image)
CELLMATE_CDR_TYPE(OccupancyGrid)
CELLMATE_CDR_TYPE(String)
CELLMATE_CDR_TYPE(TaskState)
CELLMATE_CDR_TYPE(SafetyEvent)
CELLMATE_CDR_TYPE(Metric)
CELLMATE_CDR_TYPE(Marker)
CELLMATE_CDR_TYPE(MarkerArray)
CELLMATE_CDR_TYPE(ControlState)
CELLMATE_CDR_TYPE(CameraInfo)
CELLMATE_CDR_TYPE(Log)
CELLMATE_CDR_TYPE(Clock)
#undef CELLMATE_CDR_TYPE

/// The .msg text (field lines, as in the schema's first part) of every cellmate_msgs type the episode log
/// embeds, by name ("TaskState"): what ros/cellmate_msgs/msg/<name>.msg must contain (tested).
std::vector<std::pair<std::string, std::string>> cellmate_msg_definitions();

/// The schema of message type T: `schema_of<msg::JointState>()`.
template <typename T>
const Ros2Schema& schema_of() {
  return ros2_schema(static_cast<const T*>(nullptr));
}

/// Decodes one CDR message of type T (the whole buffer, header included); an error if it is short or
/// not little-endian CDR.
template <typename T>
Result<T> deserialize(std::span<const uint8_t> data) {
  CdrReader r(data);
  T m{};
  read_cdr(r, m);
  if (!r.ok()) return make_error(ErrorCode::kParseError, "CDR: " + r.error());
  return m;
}

}  // namespace cellmate::io

// cellmate/sim/mjcf_text.hpp — the one MJCF writer of cellmate/sim: numbers that read back bit for bit, vectors,
// poses, <exclude> pairs, XML escaping. Every MJCF text goes through it: world_mjcf (mjcf.cpp) writes the document
// and the robots, cell_world.cpp the objects and the gripper into it, human.cpp the avatar's bodies. Internal to
// cellmate/sim.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

#include "cellmate/core/text.hpp"
#include "cellmate/core/types.hpp"

namespace cellmate::sim::mjcf_text {

/// %.17g by default: the generated model must reproduce the RobotModel to the last bit that matters (poses are
/// compared at 1e-9), and MJCF is read back with strtod. `digits` < 17 rounds (the avatar's bodies use 9).
inline std::string num(double v, int digits = 17) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}
inline std::string vec(const Vec3& v, int digits = 17) {
  return num(v.x(), digits) + " " + num(v.y(), digits) + " " + num(v.z(), digits);
}
inline std::string vec(double x, double y, double z) { return vec(Vec3(x, y, z)); }
/// MuJoCo quaternions are w x y z; written as given.
inline std::string quat(const Quat& q, int digits = 17) {
  return num(q.w(), digits) + " " + num(q.x(), digits) + " " + num(q.y(), digits) + " " + num(q.z(), digits);
}
/// The rotation as a unit quaternion.
inline std::string quat(const Mat3& r) { return quat(Quat(r).normalized()); }
inline std::string pose_attrs(const Iso3& t) {
  return "pos=\"" + vec(t.translation()) + "\" quat=\"" + quat(t.linear()) + "\"";
}
using cellmate::xml_escape;  // cellmate/core/text.hpp
/// A child of <contact>: no contact between the two bodies (names unescaped).
inline std::string exclude(std::string_view body1, std::string_view body2) {
  return "<exclude body1=\"" + xml_escape(body1) + "\" body2=\"" + xml_escape(body2) + "\"/>\n";
}

}  // namespace cellmate::sim::mjcf_text

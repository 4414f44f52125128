// cellmate/sim/mjcf_text.hpp — writing MJCF text: numbers that read back bit for bit, poses, XML escaping.
// Internal to cellmate/sim (mjcf.cpp and cell_world.cpp generate MJCF with it).
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

#include "cellmate/core/text.hpp"
#include "cellmate/core/types.hpp"

namespace cellmate::sim::mjcf_text {

/// %.17g: the generated model must reproduce the RobotModel to the last bit that matters (poses are compared
/// at 1e-9), and MJCF is read back with strtod.
inline std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
inline std::string vec(const Vec3& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
inline std::string vec(double x, double y, double z) { return vec(Vec3(x, y, z)); }
/// MuJoCo quaternions are w x y z.
inline std::string quat(const Mat3& r) {
  Quat q(r);
  q.normalize();
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}
inline std::string pose_attrs(const Iso3& t) {
  return "pos=\"" + vec(t.translation()) + "\" quat=\"" + quat(t.linear()) + "\"";
}
using cellmate::xml_escape;  // cellmate/core/text.hpp

}  // namespace cellmate::sim::mjcf_text

// `cellmate ik --robot NAME --xyz X Y Z --rpy ROLL PITCH YAW [--json]` and `cellmate ik --robot NAME --poses FILE|-`:
// every inverse kinematics solution of a tool pose (cellmate/ik/solve_all.hpp: analytic for the Gen3 lite, numeric
// multi-start otherwise).
//
// The pose is the one `cellmate fk` prints: the tool in the world, position in m, R = Rz(yaw) Ry(pitch) Rx(roll)
// (seed 003 eq. (23)), so `cellmate fk --q <a returned q>` gives the pose back. Joint values are in the robot's
// joint convention (rad). --poses reads one pose per line, `x y z roll pitch yaw`, '#' starts a comment, blank lines
// are skipped, and prints one JSON object per pose line; a malformed line stops with `FILE:LINE:COLUMN: message`
// (exit 2) after the lines before it were printed.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cellmate/core/se3.hpp"
#include "cellmate/ik/solve_all.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cli_common.hpp"

namespace cellmate::cli {
namespace {

struct IkArgs {
  std::string robot;
  std::vector<std::string> xyz;
  std::vector<std::string> rpy;
  std::string poses;
  bool json = false;
};

nlohmann::json to_json(const ik::AllSolutions& all) {
  nlohmann::json sols = nlohmann::json::array();
  for (const ik::IkSolution& s : all.solutions) {
    std::vector<double> q(s.q.data(), s.q.data() + s.q.size());
    sols.push_back({{"q", q},
                    {"within_limits", s.within_limits},
                    {"residual", std::max(s.position_error_m, s.rotation_error_rad)}});
  }
  return {{"solver", all.solver}, {"solutions", sols}};
}

ik::AllSolutions solve(const robot::RobotModel& m, const Vec3& xyz, const Vec3& rpy) {
  ik::AllSolutions all;
  const JointVector seed = JointVector::Zero(m.dof());
  const ik::IkResult r = ik::solve_all(m, pose_from_xyz_rpy(xyz, rpy), seed, all);
  if (r == ik::IkResult::kInvalidInput) throw BadInput{"the pose is not usable (not finite)"};
  return all;  // kNoSolution: an empty list
}

void print_table(const robot::RobotModel& m, const ik::AllSolutions& all) {
  int within = 0;
  for (const ik::IkSolution& s : all.solutions) within += s.within_limits;
  std::printf("robot %s, solver %s: %zu solution%s, %d within the joint limits\n", m.name().c_str(), all.solver,
              all.solutions.size(), all.solutions.size() == 1 ? "" : "s", within);
  if (all.solutions.empty()) return;
  std::printf("%3s  %-*s  %-6s  %s\n", "#", 10 * m.dof() - 1, "q [rad]", "limits", "residual");
  for (size_t i = 0; i < all.solutions.size(); ++i) {
    const ik::IkSolution& s = all.solutions[i];
    std::string q;
    char buf[32];
    for (int j = 0; j < s.q.size(); ++j) {
      std::snprintf(buf, sizeof buf, "%s%9.5f", j ? " " : "", s.q[j]);
      q += buf;
    }
    std::printf("%3zu  %s  %-6s  %.1e\n", i + 1, q.c_str(), s.within_limits ? "ok" : "out",
                std::max(s.position_error_m, s.rotation_error_rad));
  }
}

/// One pose line: 6 finite numbers, or a `FILE:LINE:COLUMN: message` on stderr and exit 2.
[[noreturn]] void line_error(const std::string& file, int line, size_t column, const std::string& message) {
  std::fflush(stdout);  // the lines before were printed; keep them before the error
  std::fprintf(stderr, "%s:%d:%zu: %s\n", file.c_str(), line, column, message.c_str());
  throw ExitCode{kExitBadInput};
}

void run_poses(const robot::RobotModel& m, const std::string& path) {
  std::ifstream file;
  std::istream* in = &std::cin;
  const std::string name = path == "-" ? "<stdin>" : path;
  if (path != "-") {
    file.open(path);
    if (!file) throw BadInput{"--poses: cannot open '" + path + "'"};
    in = &file;
  }
  std::string text;
  int line_no = 0;
  while (std::getline(*in, text)) {
    ++line_no;
    const size_t hash = text.find('#');
    const size_t end = hash == std::string::npos ? text.size() : hash;
    double v[6];
    int n = 0;
    size_t i = 0;
    while (true) {
      while (i < end && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r')) ++i;
      if (i >= end) break;
      size_t j = i;
      while (j < end && text[j] != ' ' && text[j] != '\t' && text[j] != '\r') ++j;
      if (n == 6) line_error(name, line_no, i + 1, "expected 6 numbers (x y z roll pitch yaw), found more");
      const char* first = text.data() + i;
      const char* last = text.data() + j;
      if (*first == '+') ++first;
      double x = 0.0;
      const auto [ptr, ec] = std::from_chars(first, last, x);
      if (ec != std::errc() || ptr != last || !std::isfinite(x))
        line_error(name, line_no, i + 1, "'" + text.substr(i, j - i) + "' is not a finite number");
      v[n++] = x;
      i = j;
    }
    if (n == 0) continue;  // blank or comment
    if (n < 6)
      line_error(name, line_no, end + 1, "expected 6 numbers (x y z roll pitch yaw), found " + std::to_string(n));
    const ik::AllSolutions all = solve(m, Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5]));
    std::printf("%s\n", to_json(all).dump().c_str());
  }
}

void run_ik(const IkArgs& a) {
  const Result<robot::RobotModel> m = robot::builtin_robot(a.robot);
  if (!m) throw BadInput{m.error().message};
  const bool single = !a.xyz.empty() || !a.rpy.empty();
  if (single == !a.poses.empty()) throw BadInput{"give either --xyz and --rpy, or --poses FILE (- for stdin)"};
  if (!single) return run_poses(*m, a.poses);
  const std::vector<double> xyz = parse_numbers(a.xyz, "--xyz"), rpy = parse_numbers(a.rpy, "--rpy");
  if (xyz.size() != 3) throw BadInput{"--xyz: expected 3 values (m), got " + std::to_string(xyz.size())};
  if (rpy.size() != 3) throw BadInput{"--rpy: expected 3 values (rad), got " + std::to_string(rpy.size())};
  const ik::AllSolutions all = solve(*m, Vec3(xyz[0], xyz[1], xyz[2]), Vec3(rpy[0], rpy[1], rpy[2]));
  if (a.json)
    std::printf("%s\n", to_json(all).dump().c_str());
  else
    print_table(*m, all);
}

}  // namespace

void add_ik_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "ik", "Inverse kinematics: every joint solution of a tool pose (analytic for gen3_lite, numeric otherwise)");
  auto a = std::make_shared<IkArgs>();
  cmd->add_option("--robot", a->robot, "Built-in robot name (see 'cellmate robots')")->required();
  cmd->add_option("--xyz", a->xyz, "Tool position in the world, m")->allow_extra_args()->expected(1, 3);
  cmd->add_option("--rpy", a->rpy, "Tool orientation, rad: R = Rz(yaw) Ry(pitch) Rx(roll), as 'cellmate fk' prints")
      ->allow_extra_args()
      ->expected(1, 3);
  cmd->add_option("--poses", a->poses,
                  "File of poses, one 'x y z roll pitch yaw' per line ('-' = stdin); prints JSON lines");
  cmd->add_flag("--json", a->json, "Print JSON: {solver, solutions: [{q, within_limits, residual}]}");
  cmd->callback([a] { run_ik(*a); });
}

}  // namespace cellmate::cli

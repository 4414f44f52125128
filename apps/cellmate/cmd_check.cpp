// `cellmate check FILE...`: validates scenario files before any simulation starts.
//
// Every problem goes to stderr as `file:line:column: message`, one per line (the format compilers use,
// so editors jump to it); exit 2 if any file has a problem, else one "ok" summary line per file.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "cellmate/app/cell_catalog.hpp"
#include "cellmate/io/scenario.hpp"
#include "cli_common.hpp"

namespace cellmate::cli {
namespace {

int run_check(const std::vector<std::string>& files) {
  bool bad = false;
  for (const std::string& f : files) {
    const io::ScenarioResult r = io::load_scenario_file(f);
    if (!r) {
      bad = true;
      for (const io::Diagnostic& d : r.problems()) std::fprintf(stderr, "%s\n", d.to_string().c_str());
      continue;
    }
    // The scenario against its cell's declaration: parameters, roles and bindings, the cell's own rules.
    if (const std::vector<io::Diagnostic> problems = app::check_cell(*r); !problems.empty()) {
      bad = true;
      for (const io::Diagnostic& d : problems) std::fprintf(stderr, "%s\n", d.to_string().c_str());
      continue;
    }
    std::printf("%s: ok (cell %s, %zu robots, %zu objects, %zu sensors, duration %g s)\n", f.c_str(),
                io::to_string(r->cell), r->robots.size(), r->objects.size(), r->sensors.size(), r->duration_s);
  }
  return bad ? kExitBadInput : kExitOk;
}

}  // namespace

void add_check_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("check", "Validate scenario files; print every problem as file:line:column: message");
  auto files = std::make_shared<std::vector<std::string>>();
  cmd->add_option("FILE", *files, "Scenario YAML files")->required();
  // The problems are already printed, one per line, so leave with the code alone (no "cellmate: ..." line).
  cmd->callback([files] {
    if (const int rc = run_check(*files); rc != kExitOk) throw ExitCode{rc};
  });
}

}  // namespace cellmate::cli

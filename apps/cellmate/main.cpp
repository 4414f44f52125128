// apps/cellmate/main.cpp — the `cellmate` command-line tool (CLI11).
//
// Subcommands register themselves in cmd_*.cpp. Contract: exit 0 on success, 2 on bad input with one
// line on stderr, 1 on an internal error; never a crash or a stack trace.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"

int main(int argc, char** argv) {
  using namespace cellmate::cli;
  CLI::App app{
      "cellmate — human-robot collaborative manufacturing cells: algorithms, simulation, tools.\n"
      "Safety functions in cellmate are for design, simulation and validation; they are not a\n"
      "certified safety function (ISO 13849).",
      "cellmate"};
  app.set_version_flag("--version", std::string("cellmate ") + CELLMATE_VERSION);
  app.require_subcommand(1);
  app.fallthrough(false);
  add_robots_command(app);
  add_fk_command(app);
  add_ik_command(app);
  add_bench_command(app);
  add_check_command(app);
  add_params_command(app);
  add_run_command(app);
  add_log_command(app);
  add_report_command(app);
  add_compare_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "cellmate: %s (see 'cellmate --help')\n", e.what());
    return kExitBadInput;
  } catch (const ExitCode& e) {
    return e.code;
  } catch (const BadInput& e) {
    std::fprintf(stderr, "cellmate: %s\n", e.message.c_str());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cellmate: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return kExitOk;
}

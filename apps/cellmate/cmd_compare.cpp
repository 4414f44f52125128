// `cellmate compare DIR_A DIR_B [DIR...] [--out FILE.md] [--json FILE]`: the outcome of runs side by side.
//
// Reads each DIR/summary.json (as `cellmate run` writes it) and prints one Markdown table, one column per run
// (its scenario name) and one row per outcome metric any of them has, where the items ended, the minimum
// human–robot distance, safety events, and simulated and wall time; "—" where a run lacks a row. This is the
// adaptive-vs-stiff table of seed 000 (Fig. 10) for any pair of runs. `cellmate report DIR --compare OTHER`
// puts the same table in DIR's report. Bad input (a missing directory, malformed JSON): one line
// `FILE: message` (`FILE:LINE:COLUMN: message` for a JSON syntax error), exit 2.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "cellmate/io/report.hpp"
#include "cli_common.hpp"

namespace cellmate::cli {
namespace {

struct CompareArgs {
  std::vector<std::string> dirs;
  std::string out, json;
};

void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (f) f << text;
  if (!f) throw BadInput{path + ": cannot write"};
}

void run_compare(const CompareArgs& a) {
  auto c = io::compare_run_dirs(a.dirs);
  if (!c) throw BadInput{c.error().message};
  const std::string md = io::comparison_markdown(*c);
  if (a.out.empty())
    std::fputs(md.c_str(), stdout);
  else
    write_file(a.out, md);
  if (!a.json.empty()) write_file(a.json, io::comparison_json(*c) + "\n");
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("compare", "Compare runs' outcomes (DIR/summary.json) in one table");
  auto a = std::make_shared<CompareArgs>();
  cmd->add_option("DIR", a->dirs, "Run directories (or their summary.json), two or more")->required()->expected(2, -1);
  cmd->add_option("--out", a->out, "Write the Markdown table here instead of to stdout");
  cmd->add_option("--json", a->json, "Also write the table as JSON here");
  cmd->callback([a] { run_compare(*a); });
}

}  // namespace cellmate::cli

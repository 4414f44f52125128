// `cellmate report DIR [--out FILE] [--compare OTHER_DIR...]`: (re)makes DIR/report.html from DIR/episode.mcap.
//
// DIR may also be the .mcap file itself; the page then goes beside it as report.html. A truncated log still
// gives a report (the page says where the log was cut). With --compare, the page gets a "Comparison" section:
// DIR's outcome beside the other runs' (each DIR/summary.json), the table `cellmate compare` prints. A missing
// or non-MCAP file, a missing or malformed summary.json: one line, exit 2.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cellmate/io/report.hpp"
#include "cli_common.hpp"

namespace cellmate::cli {
namespace {

namespace fs = std::filesystem;

struct ReportArgs {
  std::string dir;
  std::string out;
  std::vector<std::string> compare;
};

void run_report(const ReportArgs& a) {
  fs::path mcap = a.dir;
  std::error_code ec;
  if (fs::is_directory(mcap, ec)) mcap /= "episode.mcap";
  if (!fs::is_regular_file(mcap, ec)) throw BadInput{mcap.string() + ": no episode log here"};
  const fs::path html = a.out.empty() ? mcap.parent_path() / "report.html" : fs::path(a.out);
  io::ReportOptions options;
  if (!a.compare.empty()) {
    // This run first, then the others in the order given.
    std::vector<std::string> dirs{mcap.parent_path().empty() ? std::string(".") : mcap.parent_path().string()};
    dirs.insert(dirs.end(), a.compare.begin(), a.compare.end());
    auto c = io::compare_run_dirs(dirs);
    if (!c) throw BadInput{c.error().message};
    options.comparison_json = io::comparison_json(*c);
  }
  if (const Status st = io::write_report(mcap.string(), html.string(), options); !st)
    throw BadInput{mcap.string() + ": " + st.error().message};
  std::printf("%s\n", html.string().c_str());
}

}  // namespace

void add_report_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "Make DIR/report.html (plots, 3-D replay, metrics) from DIR/episode.mcap");
  auto a = std::make_shared<ReportArgs>();
  cmd->add_option("DIR", a->dir, "Run directory (or its episode.mcap)")->required();
  cmd->add_option("--out", a->out, "Write the page here instead of DIR/report.html");
  cmd->add_option("--compare", a->compare, "Other run directories: their outcome beside this run's, in the page");
  cmd->callback([a] { run_report(*a); });
}

}  // namespace cellmate::cli

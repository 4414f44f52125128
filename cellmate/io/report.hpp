// cellmate/io/report.hpp — the run report: one self-contained HTML page made from an episode log alone.
//
// `write_report(DIR/episode.mcap, DIR/report.html)` reads the MCAP (topics in cellmate/sim/episode_recorder.hpp),
// turns it into one JSON document (`report_data`) and inlines it, with the front end (uPlot, three.js and
// cellmate's report.js, bundled at build time from cellmate/io/report_web, see CMakeLists.txt), into a page that
// opens offline:
//   - header: cell, scenario, seed, outcome, safety summary (from /cellmate/run_info and /cellmate/summary);
//   - time-series plots with zoom — end-effector position desired vs measured per axis, external forces, F/T,
//     Cartesian stiffness (cells that adapt it), separation vs protective distance, speed scale, joint
//     positions — with the task-state bands shaded (seed 000 Fig. 9, seed 004 Fig. 10);
//   - a 3-D replay (three.js) of every geom in /scene posed by /tf, with a time slider that moves the plots'
//     cursor too; occupancy grids (/cellmate/occupancy_grid) drawn at the slider's time;
//   - events, faults and the metrics table.
// Long runs are decimated (per-bucket min and max, so force peaks survive) to `max_points` per plot and
// `max_replay_frames` replay samples, which keeps a 10-minute run's page at a few MB.
#pragma once

#include <string>

#include "cellmate/core/result.hpp"
#include "cellmate/io/mcap_reader.hpp"

namespace cellmate::io {

struct ReportOptions {
  int max_points = 4000;           ///< per plot series (min/max decimation)
  int max_replay_frames = 3000;    ///< 3-D replay samples over the whole run
  double max_replay_rate_Hz = 25;  ///< and at most this rate
};

/// The report's data as JSON text (what report.js reads; its fields are documented in report.cpp).
Result<std::string> report_data(const McapReader& log, const ReportOptions& options = {});

/// The whole page for `data_json` (the front end inlined). Fails only if the build has no bundled front end.
Result<std::string> report_html(const std::string& data_json);

/// Reads `mcap_path` (a truncated log is reported in the page, not refused) and writes `html_path` atomically.
Status write_report(const std::string& mcap_path, const std::string& html_path, const ReportOptions& options = {});

}  // namespace cellmate::io

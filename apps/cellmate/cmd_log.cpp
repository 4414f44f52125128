// `cellmate log FILE|DIR [--topic T] [--limit N]`: reads an episode log (MCAP); for a run directory, its
// episode.mcap (as `cellmate report DIR` does).
//
// Without --topic: one line per topic (message count, schema, first and last stamp) and whether the file was
// cut short (a run killed mid-way still reads up to its last complete record; the note goes to stderr, exit 0).
// With --topic: that topic's messages as JSON lines (the types cellmate decodes; others as size only).
// A missing file or one that is not MCAP: one line on stderr, exit 2.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cellmate/io/mcap_reader.hpp"
#include "cli_common.hpp"

namespace cellmate::cli {
namespace {

struct LogArgs {
  std::string file;
  std::string topic;
  long long limit = -1;
};

void run_log(LogArgs a) {
  std::error_code ec;
  if (std::filesystem::is_directory(a.file, ec)) {
    a.file = (std::filesystem::path(a.file) / "episode.mcap").string();
    if (!std::filesystem::is_regular_file(a.file, ec)) throw BadInput{a.file + ": no episode log here"};
  }
  auto r = io::McapReader::open(a.file);
  if (!r) throw BadInput{a.file + ": " + r.error().message};
  if (r->truncated())
    std::fprintf(stderr, "%s: %s (every complete record before it is read)\n", a.file.c_str(), r->truncation().c_str());
  for (const std::string& problem : r->problems())  // e.g. a chunk whose CRC does not match: its messages are left out
    std::fprintf(stderr, "%s: %s\n", a.file.c_str(), problem.c_str());
  if (a.topic.empty()) {
    std::printf("%-34s %9s  %-32s %12s %12s\n", "topic", "messages", "schema", "first (s)", "last (s)");
    for (const io::McapTopicStats& t : r->topic_stats())
      std::printf("%-34s %9llu  %-32s %12.3f %12.3f\n", t.topic.c_str(), static_cast<unsigned long long>(t.count),
                  t.schema_name.c_str(), t.count ? double(t.first_log_time_ns) * 1e-9 : 0.0,
                  t.count ? double(t.last_log_time_ns) * 1e-9 : 0.0);
    return;
  }
  int channel = -1;
  for (const io::McapChannel& c : r->channels())
    if (c.topic == a.topic) channel = c.id;
  if (channel < 0) throw BadInput{a.file + ": no topic '" + a.topic + "' (see `cellmate log " + a.file + "`)"};
  long long n = 0;
  for (const io::McapMessage& m : r->messages()) {
    if (m.channel_id != channel) continue;
    if (a.limit >= 0 && n >= a.limit) break;
    auto line = r->to_json_line(m);
    if (line)
      std::printf("%s\n", line->c_str());
    else
      std::printf("{\"log_time_ns\": %llu, \"bytes\": %zu}\n", static_cast<unsigned long long>(m.log_time_ns),
                  m.data.size());
    ++n;
  }
}

}  // namespace

void add_log_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("log", "Read an episode log (MCAP): topics, counts and times, or one topic as JSON");
  auto a = std::make_shared<LogArgs>();
  cmd->add_option("FILE", a->file, "episode.mcap, or a run directory holding one")->required();
  cmd->add_option("--topic", a->topic, "Print this topic's messages as JSON lines");
  cmd->add_option("--limit", a->limit, "At most N messages")->check(non_negative());
  cmd->callback([a] { run_log(*a); });
}

}  // namespace cellmate::cli

// cellmate/io/mcap_writer.hpp — writes MCAP files (https://mcap.dev/spec, major version 0), by hand.
//
// Why by hand: Debian 12 packages no MCAP C++ library (`apt-cache search mcap` lists only unrelated
// packages), and the subset an episode log needs is small.
//
// Layout written (spec "File Structure"):
//   Magic, Header(profile "ros2", library "cellmate"),
//   data section: Schema / Channel records as they are added, unchunked Message records as they are
//   written, DataEnd(data_section_crc),
//   summary section (on close()): every Schema, every Channel, one Statistics record,
//   summary offset section: one SummaryOffset per group (Schema, Channel, Statistics),
//   Footer(summary_start, summary_offset_start, summary_crc), Magic.
// CRCs: data_section_crc and summary_crc are computed (CRC-32/ISO-HDLC, as the spec requires), so tools
// that validate them can; the spec allows 0 for both ("not available"), which `compute_crcs = false`
// writes instead. Unchunked Message records have no CRC field. No chunks, hence no compression,
// MessageIndex or ChunkIndex records (the spec makes all three optional).
//
// Crash safety: every record is written whole and in order, with no index that must be patched later,
// so a file cut at any byte (kill -9, a full disk) is a valid MCAP prefix: McapReader returns every
// complete record before the cut and reports the file as truncated.
// How much is lost on a crash depends on flushing (McapWriterOptions::flush_interval_ms):
//   0   -> fflush() after every record: a killed process loses nothing that write() returned from, at
//          the price of one write(2) syscall per message;
//   N>0 -> fflush() in write() when N ms (steady clock) have passed since the last flush: at most the
//          last N ms of messages (plus whatever the stdio buffer holds) are lost, with far fewer
//          syscalls. The check runs only in write(): after the last message the tail stays buffered
//          until close() (there is no timer thread).
// Measured (1 kHz JointState(7) + WrenchStamped, 120k messages, `mcap_write_sample --bench`, Release,
// shared 2-core machine): ~4 µs/message with a flush per record, ~1.2–1.8 µs with 10–100 ms, of which
// ~0.5 µs is building + CDR-serializing the message and ~0.3–0.6 µs the CRC.
// fflush() hands bytes to the kernel only: that survives a process crash, not a power cut (close()
// fsyncs the finished file; after a power cut a file system may also leave zeros at the end, which the
// reader skips as unknown records before reporting the truncation).
//
// Times are nanoseconds (log_time: when cellmate logged it; publish_time: when it was produced), on
// whatever clock the caller uses consistently (cellmate: simulation time since the episode start).
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "cellmate/core/result.hpp"

namespace cellmate::io {

struct McapWriterOptions {
  std::string profile = "ros2";      ///< Header.profile (spec "Profiles": ros1, ros2, or custom)
  std::string library = "cellmate";  ///< Header.library: the writer's name
  uint32_t flush_interval_ms = 0;    ///< 0: fflush after every record; else at most every N ms
  bool compute_crcs = true;          ///< false: write 0 ("not available") in DataEnd and Footer
  bool fsync_on_close = true;        ///< fsync(2) the file in close()
};

class McapWriter {
 public:
  /// Creates (truncates) the file and writes magic + Header.
  static Result<McapWriter> open(const std::string& path, McapWriterOptions options = {});

  McapWriter(McapWriter&& other) noexcept;
  McapWriter& operator=(McapWriter&& other) noexcept;
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;
  ~McapWriter();  // close()s if still open (errors are then lost; call close() to see them)

  /// Writes a Schema record; returns its id (1, 2, ...; 0 means "no schema" in the spec). 0 on error.
  uint16_t add_schema(const std::string& name, const std::string& encoding, std::span<const uint8_t> data);
  uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& text);
  /// Writes a Channel record; returns its id (0, 1, ...) or 0xFFFF on error (unknown schema, closed file).
  uint16_t add_channel(const std::string& topic, uint16_t schema_id, const std::string& message_encoding = "cdr",
                       const std::map<std::string, std::string>& metadata = {});

  /// Writes one Message record (spec "Message (op=0x05)").
  Status write(uint16_t channel_id, uint32_t sequence, uint64_t log_time_ns, uint64_t publish_time_ns,
               std::span<const uint8_t> data);

  /// DataEnd, summary, summary offsets, Footer, Magic; flushes, fsyncs and closes. Idempotent.
  Status close();

  bool is_open() const noexcept { return file_ != nullptr; }
  uint64_t bytes_written() const noexcept { return offset_; }
  uint64_t message_count() const noexcept { return message_count_; }

 private:
  McapWriter() = default;
  Status emit(uint8_t opcode, const std::vector<uint8_t>& content, bool data_section = true);
  Status maybe_flush();

  struct SchemaRec {
    uint16_t id;
    std::string name, encoding;
    std::vector<uint8_t> data;
  };
  struct ChannelRec {
    uint16_t id, schema_id;
    std::string topic, encoding;
    std::map<std::string, std::string> metadata;
  };

  std::FILE* file_ = nullptr;
  std::string path_;
  McapWriterOptions opt_;
  uint64_t offset_ = 0;    // bytes written so far == offset of the next record
  uint32_t data_crc_ = 0;  // running CRC of the data section (pre/post-conditioned, see crc32_update)
  uint32_t summary_crc_ = 0;
  bool in_summary_ = false;
  std::vector<SchemaRec> schemas_;
  std::vector<ChannelRec> channels_;
  std::map<uint16_t, uint64_t> channel_counts_;
  uint64_t message_count_ = 0;
  uint64_t first_time_ = 0, last_time_ = 0;
  std::chrono::steady_clock::time_point last_flush_{};
  std::vector<uint8_t> scratch_;  // one record, reused
};

/// CRC-32 (ISO-HDLC / zlib: reflected polynomial 0xEDB88320, init and xorout 0xFFFFFFFF) — the CRC the
/// MCAP spec uses. `crc` is the previous result (0 to start); chaining calls equals one call on the
/// concatenation.
uint32_t crc32_update(uint32_t crc, std::span<const uint8_t> data);

}  // namespace cellmate::io

// cellmate/io/mcap_writer.cpp — MCAP records, written by hand from https://mcap.dev/spec (section names
// below are the spec's). All integers are little endian; "string" is uint32 byte length + UTF-8 bytes;
// "bytes" in Schema is uint32 length + bytes; Map<K,V> is uint32 byte length of the entries + entries.
#include "cellmate/io/mcap_writer.hpp"

#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <limits>

namespace cellmate::io {
namespace {

constexpr std::array<uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};  // spec "Magic"

// Opcodes, spec "Records".
constexpr uint8_t kOpHeader = 0x01, kOpFooter = 0x02, kOpSchema = 0x03, kOpChannel = 0x04, kOpMessage = 0x05,
                  kOpStatistics = 0x0B, kOpSummaryOffset = 0x0E, kOpDataEnd = 0x0F;

void put_u8(std::vector<uint8_t>& b, uint8_t v) { b.push_back(v); }
void put_u16(std::vector<uint8_t>& b, uint16_t v) {
  for (int i = 0; i < 2; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_u32(std::vector<uint8_t>& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_u64(std::vector<uint8_t>& b, uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_str(std::vector<uint8_t>& b, const std::string& s) {
  put_u32(b, static_cast<uint32_t>(s.size()));
  b.insert(b.end(), s.begin(), s.end());
}

std::array<uint32_t, 256> make_crc_table() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) ? (0xEDB88320U ^ (c >> 1)) : (c >> 1);
    t[i] = c;
  }
  return t;
}

Error io_error(const std::string& what, const std::string& path) {
  return make_error(ErrorCode::kInternal, "mcap: " + what + " '" + path + "': " + std::strerror(errno));
}

}  // namespace

uint32_t crc32_update(uint32_t crc, std::span<const uint8_t> data) {
  static const std::array<uint32_t, 256> table = make_crc_table();
  uint32_t c = ~crc;
  for (uint8_t byte : data) c = table[(c ^ byte) & 0xFFU] ^ (c >> 8);
  return ~c;
}

Result<McapWriter> McapWriter::open(const std::string& path, McapWriterOptions options) {
  McapWriter w;
  w.file_ = std::fopen(path.c_str(), "wb");
  if (w.file_ == nullptr) return io_error("cannot create", path);
  w.path_ = path;
  w.opt_ = std::move(options);
  w.last_flush_ = std::chrono::steady_clock::now();
  if (std::fwrite(kMagic.data(), 1, kMagic.size(), w.file_) != kMagic.size()) return io_error("cannot write", path);
  w.offset_ = kMagic.size();
  if (w.opt_.compute_crcs) w.data_crc_ = crc32_update(0, kMagic);
  // Header (op=0x01): profile, library.
  std::vector<uint8_t> c;
  put_str(c, w.opt_.profile);
  put_str(c, w.opt_.library);
  if (Status s = w.emit(kOpHeader, c); !s) return s.error();
  if (std::fflush(w.file_) != 0) return io_error("cannot flush", path);
  return w;
}

McapWriter::McapWriter(McapWriter&& o) noexcept { *this = std::move(o); }

McapWriter& McapWriter::operator=(McapWriter&& o) noexcept {
  if (this != &o) {
    if (file_ != nullptr) (void)close();
    file_ = o.file_;
    o.file_ = nullptr;
    path_ = std::move(o.path_);
    opt_ = std::move(o.opt_);
    offset_ = o.offset_;
    data_crc_ = o.data_crc_;
    summary_crc_ = o.summary_crc_;
    in_summary_ = o.in_summary_;
    schemas_ = std::move(o.schemas_);
    channels_ = std::move(o.channels_);
    channel_counts_ = std::move(o.channel_counts_);
    message_count_ = o.message_count_;
    first_time_ = o.first_time_;
    last_time_ = o.last_time_;
    last_flush_ = o.last_flush_;
    scratch_ = std::move(o.scratch_);
  }
  return *this;
}

McapWriter::~McapWriter() {
  if (file_ != nullptr) (void)close();
}

// One record: opcode (uint8), content length (uint64), content — spec "Records". Updates the running
// CRC of the section it belongs to.
Status McapWriter::emit(uint8_t opcode, const std::vector<uint8_t>& content, bool data_section) {
  if (file_ == nullptr) return make_error(ErrorCode::kInvalidArgument, "mcap: writer is closed");
  std::array<uint8_t, 9> head{};
  head[0] = opcode;
  const uint64_t len = content.size();
  for (int i = 0; i < 8; ++i) head[1 + i] = static_cast<uint8_t>(len >> (8 * i));
  if (std::fwrite(head.data(), 1, head.size(), file_) != head.size() ||
      std::fwrite(content.data(), 1, content.size(), file_) != content.size()) {
    return io_error("cannot write", path_);
  }
  offset_ += head.size() + content.size();
  if (opt_.compute_crcs) {
    uint32_t& crc = data_section ? data_crc_ : summary_crc_;
    crc = crc32_update(crc32_update(crc, head), content);
  }
  return {};
}

Status McapWriter::maybe_flush() {
  const auto now = std::chrono::steady_clock::now();
  if (opt_.flush_interval_ms == 0 || now - last_flush_ >= std::chrono::milliseconds(opt_.flush_interval_ms)) {
    if (std::fflush(file_) != 0) return io_error("cannot flush", path_);
    last_flush_ = now;
  }
  return {};
}

uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, const std::string& text) {
  return add_schema(name, encoding,
                    std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, std::span<const uint8_t> data) {
  if (file_ == nullptr || schemas_.size() >= std::numeric_limits<uint16_t>::max() - 1) return 0;
  SchemaRec s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, {data.begin(), data.end()}};
  // Schema (op=0x03): id uint16 (0 is reserved for "no schema"), name, encoding, data (uint32 + bytes).
  std::vector<uint8_t> c;
  put_u16(c, s.id);
  put_str(c, s.name);
  put_str(c, s.encoding);
  put_u32(c, static_cast<uint32_t>(s.data.size()));
  c.insert(c.end(), s.data.begin(), s.data.end());
  if (!emit(kOpSchema, c) || !maybe_flush()) return 0;
  schemas_.push_back(std::move(s));
  return schemas_.back().id;
}

namespace {
std::vector<uint8_t> channel_content(uint16_t id, uint16_t schema_id, const std::string& topic,
                                     const std::string& encoding, const std::map<std::string, std::string>& md) {
  // Channel (op=0x04): id uint16, schema_id uint16, topic, message_encoding, metadata Map<string, string>.
  std::vector<uint8_t> c;
  put_u16(c, id);
  put_u16(c, schema_id);
  put_str(c, topic);
  put_str(c, encoding);
  std::vector<uint8_t> m;
  for (const auto& [k, v] : md) {
    put_str(m, k);
    put_str(m, v);
  }
  put_u32(c, static_cast<uint32_t>(m.size()));
  c.insert(c.end(), m.begin(), m.end());
  return c;
}
}  // namespace

uint16_t McapWriter::add_channel(const std::string& topic, uint16_t schema_id, const std::string& message_encoding,
                                 const std::map<std::string, std::string>& metadata) {
  if (file_ == nullptr || channels_.size() >= 0xFFFE) return 0xFFFF;
  if (schema_id > schemas_.size()) return 0xFFFF;  // 0 (no schema) or an id add_schema returned
  ChannelRec ch{static_cast<uint16_t>(channels_.size()), schema_id, topic, message_encoding, metadata};
  if (!emit(kOpChannel, channel_content(ch.id, ch.schema_id, ch.topic, ch.encoding, ch.metadata)) || !maybe_flush()) {
    return 0xFFFF;
  }
  channels_.push_back(std::move(ch));
  return channels_.back().id;
}

Status McapWriter::write(uint16_t channel_id, uint32_t sequence, uint64_t log_time_ns, uint64_t publish_time_ns,
                         std::span<const uint8_t> data) {
  if (file_ == nullptr) return make_error(ErrorCode::kInvalidArgument, "mcap: writer is closed");
  if (channel_id >= channels_.size()) {
    return make_error(ErrorCode::kInvalidArgument, "mcap: unknown channel id " + std::to_string(channel_id));
  }
  // Message (op=0x05): channel_id uint16, sequence uint32, log_time uint64, publish_time uint64, data (rest).
  scratch_.clear();
  put_u16(scratch_, channel_id);
  put_u32(scratch_, sequence);
  put_u64(scratch_, log_time_ns);
  put_u64(scratch_, publish_time_ns);
  scratch_.insert(scratch_.end(), data.begin(), data.end());
  if (Status s = emit(kOpMessage, scratch_); !s) return s;
  if (message_count_ == 0 || log_time_ns < first_time_) first_time_ = log_time_ns;
  if (message_count_ == 0 || log_time_ns > last_time_) last_time_ = log_time_ns;
  ++message_count_;
  ++channel_counts_[channel_id];
  return maybe_flush();
}

Status McapWriter::close() {
  if (file_ == nullptr) return {};
  Status result;
  auto step = [&](Status s) {
    if (result && !s) result = s;
  };
  // DataEnd (op=0x0F): data_section_crc — CRC of every byte from the start of the file (leading magic
  // included) up to this record; 0 = not available.
  std::vector<uint8_t> c;
  put_u32(c, opt_.compute_crcs ? data_crc_ : 0);
  step(emit(kOpDataEnd, c));

  // Summary section ("Summary Section"): groups of records of one opcode each.
  const uint64_t summary_start = offset_;
  struct Group {
    uint8_t op;
    uint64_t start, length;
  };
  std::vector<Group> groups;
  if (!schemas_.empty()) {
    const uint64_t start = offset_;
    for (const SchemaRec& s : schemas_) {
      c.clear();
      put_u16(c, s.id);
      put_str(c, s.name);
      put_str(c, s.encoding);
      put_u32(c, static_cast<uint32_t>(s.data.size()));
      c.insert(c.end(), s.data.begin(), s.data.end());
      step(emit(kOpSchema, c, false));
    }
    groups.push_back({kOpSchema, start, offset_ - start});
  }
  if (!channels_.empty()) {
    const uint64_t start = offset_;
    for (const ChannelRec& ch : channels_) {
      step(emit(kOpChannel, channel_content(ch.id, ch.schema_id, ch.topic, ch.encoding, ch.metadata), false));
    }
    groups.push_back({kOpChannel, start, offset_ - start});
  }
  {
    // Statistics (op=0x0B): message_count u64, schema_count u16, channel_count u32, attachment_count u32,
    // metadata_count u32, chunk_count u32, message_start_time u64, message_end_time u64,
    // channel_message_counts Map<uint16, uint64>.
    const uint64_t start = offset_;
    c.clear();
    put_u64(c, message_count_);
    put_u16(c, static_cast<uint16_t>(schemas_.size()));
    put_u32(c, static_cast<uint32_t>(channels_.size()));
    put_u32(c, 0);
    put_u32(c, 0);
    put_u32(c, 0);
    put_u64(c, first_time_);
    put_u64(c, last_time_);
    put_u32(c, static_cast<uint32_t>(channel_counts_.size() * 10));
    for (const auto& [id, n] : channel_counts_) {
      put_u16(c, id);
      put_u64(c, n);
    }
    step(emit(kOpStatistics, c, false));
    groups.push_back({kOpStatistics, start, offset_ - start});
  }
  // Summary Offset section: SummaryOffset (op=0x0E): group_opcode u8, group_start u64, group_length u64.
  const uint64_t summary_offset_start = offset_;
  for (const Group& g : groups) {
    c.clear();
    put_u8(c, g.op);
    put_u64(c, g.start);
    put_u64(c, g.length);
    step(emit(kOpSummaryOffset, c, false));
  }
  // Footer (op=0x02): summary_start u64, summary_offset_start u64, summary_crc u32 — the CRC of every
  // byte from summary_start through the footer's summary_offset_start field; 0 = not available.
  std::array<uint8_t, 9 + 16> footer_head{};
  footer_head[0] = kOpFooter;
  const uint64_t footer_len = 20;
  for (int i = 0; i < 8; ++i) {
    footer_head[1 + i] = static_cast<uint8_t>(footer_len >> (8 * i));
    footer_head[9 + i] = static_cast<uint8_t>(summary_start >> (8 * i));
    footer_head[17 + i] = static_cast<uint8_t>(summary_offset_start >> (8 * i));
  }
  const uint32_t summary_crc = opt_.compute_crcs ? crc32_update(summary_crc_, footer_head) : 0;
  std::vector<uint8_t> tail(footer_head.begin(), footer_head.end());
  put_u32(tail, summary_crc);
  tail.insert(tail.end(), kMagic.begin(), kMagic.end());
  if (std::fwrite(tail.data(), 1, tail.size(), file_) != tail.size()) step(io_error("cannot write", path_));
  offset_ += tail.size();
  if (std::fflush(file_) != 0) step(io_error("cannot flush", path_));
  if (opt_.fsync_on_close && ::fsync(::fileno(file_)) != 0) step(io_error("cannot fsync", path_));
  if (std::fclose(file_) != 0) step(io_error("cannot close", path_));
  file_ = nullptr;
  return result;
}

}  // namespace cellmate::io

// cellmate/io/mcap_reader.cpp — MCAP record parsing (https://mcap.dev/spec, "Records"), by hand.
//
// Every field read is bounds-checked against its record; every record length against the file. A record
// that does not fit in the file is the truncation point; a record whose fields do not fit in its own
// length is a malformed file. One walk (detail::McapParser) over one of two sources — the bytes in memory
// (McapReader::parse) or a FILE read record by record with a reused buffer (McapReader::open, McapStream) —
// so that the whole-file and the streaming reader cannot disagree on what a file holds.
#include "cellmate/io/mcap_reader.hpp"

#include <sys/types.h>  // off_t
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>  // fopen, fread, fseeko (POSIX: 64-bit offsets)
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "cellmate/io/cdr.hpp"
#include "cellmate/io/mcap_compression.hpp"
#include "cellmate/io/mcap_writer.hpp"  // crc32_update

namespace cellmate::io {
namespace {

constexpr std::array<uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};  // spec "Magic"

/// Little-endian field reader over one record's content.
class Fields {
 public:
  explicit Fields(std::span<const uint8_t> c) : c_(c) {}
  bool ok() const { return ok_; }
  std::size_t left() const { return c_.size() - pos_; }
  template <typename T>
  T num() {
    T v{};
    if (!ok_ || left() < sizeof(T)) {
      ok_ = false;
      return v;
    }
    std::memcpy(&v, c_.data() + pos_, sizeof(T));  // host is little endian (static_assert in cdr.cpp)
    pos_ += sizeof(T);
    return v;
  }
  std::span<const uint8_t> raw(uint64_t n) {
    if (!ok_ || left() < n) {
      ok_ = false;
      return {};
    }
    auto s = c_.subspan(pos_, n);
    pos_ += n;
    return s;
  }
  std::string str() {
    auto s = raw(num<uint32_t>());
    return {reinterpret_cast<const char*>(s.data()), s.size()};
  }
  std::span<const uint8_t> rest() { return raw(left()); }

 private:
  std::span<const uint8_t> c_;
  std::size_t pos_ = 0;
  bool ok_ = true;
};

Error malformed(uint64_t offset, const std::string& what) {
  return make_error(ErrorCode::kParseError, "mcap: malformed " + what + " record at byte " + std::to_string(offset));
}

}  // namespace

// --- the bytes of a file: in memory, or read with buffered fread -------------------------------------------

namespace detail {

class Source {
 public:
  virtual ~Source() = default;
  virtual uint64_t size() const = 0;
  /// The n bytes at pos (pos + n <= size()), valid until the next read into the same buffer.
  virtual Result<std::span<const uint8_t>> read(uint64_t pos, uint64_t n, std::vector<uint8_t>& buf) = 0;
};

class MemorySource final : public Source {
 public:
  explicit MemorySource(std::span<const uint8_t> b) : b_(b) {}
  uint64_t size() const override { return b_.size(); }
  Result<std::span<const uint8_t>> read(uint64_t pos, uint64_t n, std::vector<uint8_t>&) override {
    return b_.subspan(pos, n);
  }

 private:
  std::span<const uint8_t> b_;
};

class FileSource final : public Source {
 public:
  static Result<std::unique_ptr<FileSource>> open(const std::string& path) {
    // A directory opens with fopen on Linux and fails on the first read.
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
      return make_error(ErrorCode::kInvalidArgument, "mcap: '" + path + "' is a directory, not an episode log");
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) return make_error(ErrorCode::kNotFound, "mcap: cannot open '" + path + "'");
    std::unique_ptr<FileSource> s(new FileSource(f, path));
    const bool sized = fseeko(f, 0, SEEK_END) == 0;
    const off_t end = sized ? ftello(f) : off_t(-1);
    if (end < 0 || fseeko(f, 0, SEEK_SET) != 0)
      return make_error(ErrorCode::kInvalidArgument, "mcap: cannot seek in '" + path + "'");
    s->size_ = uint64_t(end);
    std::setvbuf(f, nullptr, _IOFBF, 1U << 16);
    return s;
  }
  ~FileSource() override { std::fclose(f_); }
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;
  uint64_t size() const override { return size_; }
  Result<std::span<const uint8_t>> read(uint64_t pos, uint64_t n, std::vector<uint8_t>& buf) override {
    if (pos != at_ && fseeko(f_, off_t(pos), SEEK_SET) != 0)
      return make_error(ErrorCode::kInvalidArgument, "mcap: cannot seek in '" + path_ + "'");
    buf.resize(n);  // keeps its capacity: one buffer reused for every record
    at_ = pos;
    if (n > 0 && std::fread(buf.data(), 1, n, f_) != n) {
      at_ = ~uint64_t(0);
      return make_error(ErrorCode::kInvalidArgument,
                        "mcap: read error in '" + path_ + "' at byte " + std::to_string(pos));
    }
    at_ = pos + n;
    return std::span<const uint8_t>(buf.data(), n);
  }

 private:
  FileSource(std::FILE* f, std::string path) : f_(f), path_(std::move(path)) {}
  std::FILE* f_;
  std::string path_;
  uint64_t size_ = 0, at_ = 0;
};

// --- record parsing: one function per record type, shared by every walk --------------------------------------

Result<McapSchema> parse_schema(std::span<const uint8_t> content, uint64_t pos) {
  Fields f(content);  // id u16, name, encoding, data (u32 length + bytes)
  McapSchema s;
  s.id = f.num<uint16_t>();
  s.name = f.str();
  s.encoding = f.str();
  auto d = f.raw(f.num<uint32_t>());
  if (!f.ok() || s.id == 0) return malformed(pos, "Schema");
  s.data.assign(d.begin(), d.end());
  return s;
}

Result<McapChannel> parse_channel(std::span<const uint8_t> content, uint64_t pos) {
  Fields f(content);  // id u16, schema_id u16, topic, message_encoding, metadata Map<string,string>
  McapChannel c;
  c.id = f.num<uint16_t>();
  c.schema_id = f.num<uint16_t>();
  c.topic = f.str();
  c.message_encoding = f.str();
  Fields m(f.raw(f.num<uint32_t>()));
  while (f.ok() && m.ok() && m.left() > 0) {
    std::string k = m.str();
    std::string v = m.str();
    if (m.ok()) c.metadata[k] = v;
  }
  if (!f.ok() || !m.ok()) return malformed(pos, "Channel");
  return c;
}

Result<McapMessageView> parse_message(std::span<const uint8_t> content, uint64_t pos, uint64_t end) {
  Fields f(content);  // channel_id u16, sequence u32, log_time u64, publish_time u64, data
  McapMessageView m;
  m.channel_id = f.num<uint16_t>();
  m.sequence = f.num<uint32_t>();
  m.log_time_ns = f.num<uint64_t>();
  m.publish_time_ns = f.num<uint64_t>();
  m.data = f.rest();
  if (!f.ok()) return malformed(pos, "Message");
  m.end_offset = end;
  return m;
}

Result<McapStatistics> parse_statistics(std::span<const uint8_t> content, uint64_t pos) {
  Fields f(content);
  McapStatistics s;
  s.message_count = f.num<uint64_t>();
  s.schema_count = f.num<uint16_t>();
  s.channel_count = f.num<uint32_t>();
  s.attachment_count = f.num<uint32_t>();
  s.metadata_count = f.num<uint32_t>();
  s.chunk_count = f.num<uint32_t>();
  s.message_start_time = f.num<uint64_t>();
  s.message_end_time = f.num<uint64_t>();
  Fields m(f.raw(f.num<uint32_t>()));
  while (f.ok() && m.ok() && m.left() > 0) {
    const auto id = m.num<uint16_t>();
    const auto count = m.num<uint64_t>();
    if (m.ok()) s.channel_message_counts[id] = count;
  }
  if (!f.ok() || !m.ok()) return malformed(pos, "Statistics");
  return s;
}

// Chunk (op=0x06): message_start_time u64, message_end_time u64, uncompressed_size u64, uncompressed_crc u32,
// compression string, records (u64 length + bytes).
struct ChunkHeader {
  uint64_t message_start_time = 0, message_end_time = 0, uncompressed_size = 0;
  uint32_t crc = 0;
  std::string compression;
  std::span<const uint8_t> records;  // as stored (compressed when compression is not "")
};

Result<ChunkHeader> parse_chunk(std::span<const uint8_t> content, uint64_t pos) {
  Fields f(content);
  ChunkHeader h;
  h.message_start_time = f.num<uint64_t>();
  h.message_end_time = f.num<uint64_t>();
  h.uncompressed_size = f.num<uint64_t>();
  h.crc = f.num<uint32_t>();
  h.compression = f.str();
  h.records = f.raw(f.num<uint64_t>());
  if (!f.ok()) return malformed(pos, "Chunk");
  return h;
}

// A chunk's records, uncompressed, or why not (a problem line; the chunk is then skipped). The one place that
// knows compressions (cellmate/io/mcap_compression.hpp: "", zstd, lz4); `scratch` is reused from chunk to chunk.
Result<std::span<const uint8_t>> chunk_records(const ChunkHeader& h, std::vector<uint8_t>& scratch) {
  if (h.compression.empty()) return h.records;
  if (Status s = decompress(h.compression, h.records, h.uncompressed_size, scratch); !s) return s.error();
  return std::span<const uint8_t>(scratch);
}

// The walk over a file's records (spec "Records"), front to back. Messages go to `sink` as views; a chunk's
// messages only after the whole chunk proved good. Everything else lands in `log`.
class McapParser {
 public:
  using Sink = std::function<void(const McapLog&, const McapChannel&, const McapSchema*, const McapMessageView&)>;
  McapParser(McapLog& log, Source& src, Sink sink) : r_(log), src_(src), sink_(std::move(sink)) {}

  Status run() {
    McapLog& r = r_;
    const uint64_t size = src_.size();
    const std::size_t n_magic = std::min<uint64_t>(size, kMagic.size());
    auto head = src_.read(0, n_magic, buf_);
    if (!head) return head.error();
    if (!std::equal(head->begin(), head->end(), kMagic.begin()))
      return make_error(ErrorCode::kParseError, "mcap: not an MCAP file (bad magic)");
    auto stop = [&r](uint64_t at, const std::string& why) {
      r.truncated_ = true;
      r.truncation_ = "truncated at byte " + std::to_string(at) + ": " + why;
      return Status{};
    };
    if (size < kMagic.size()) return stop(size, "inside the leading magic");  // e.g. the empty file of a crash
    uint64_t pos = kMagic.size();
    bool first = true;
    while (true) {
      if (pos == size) return stop(pos, "no Footer");
      if (size - pos < 9) return stop(pos, "inside a record's opcode/length");
      auto oplen = src_.read(pos, 9, buf_);
      if (!oplen) return oplen.error();
      const uint8_t op = (*oplen)[0];
      uint64_t len = 0;
      std::memcpy(&len, oplen->data() + 1, 8);
      if (len > size - pos - 9)
        return stop(pos, "inside a record (opcode " + std::to_string(op) + ", " + std::to_string(len) + " bytes)");
      const uint64_t end = pos + 9 + len;
      if (first && op != 0x01) return make_error(ErrorCode::kParseError, "mcap: the first record is not a Header");
      first = false;
      auto content = src_.read(pos + 9, len, buf_);
      if (!content) return content.error();
      Fields f(*content);
      switch (op) {
        case 0x01:  // Header: profile, library
          r.profile_ = f.str();
          r.library_ = f.str();
          if (!f.ok()) return malformed(pos, "Header");
          break;
        case 0x02: {  // Footer: summary_start, summary_offset_start, summary_crc; then the trailing magic
          r.summary_start_ = f.num<uint64_t>();
          (void)f.num<uint64_t>();
          (void)f.num<uint32_t>();
          if (!f.ok()) return malformed(pos, "Footer");
          const std::size_t n_tail = std::min<uint64_t>(size - end, kMagic.size());
          auto tail = src_.read(end, n_tail, buf_);
          if (!tail) return tail.error();
          if (!std::equal(tail->begin(), tail->end(), kMagic.begin()))
            return make_error(ErrorCode::kParseError, "mcap: bad trailing magic");
          if (n_tail < kMagic.size()) return stop(end, "inside the trailing magic");
          r.footer_ = true;
          return {};
        }
        case 0x03:
        case 0x04:
        case 0x05:
          if (Status s = record(nullptr, op, *content, pos, end); !s) return s;
          break;
        case 0x06:
          if (Status s = chunk(*content, pos, end); !s) return s;
          break;
        case 0x0B: {  // Statistics
          auto st = parse_statistics(*content, pos);
          if (!st) return st.error();
          r.stats_ = std::move(*st);
          break;
        }
        case 0x0F:  // DataEnd: data_section_crc (not checked here)
          r.data_end_ = true;
          break;
        case 0x08:  // ChunkIndex: only counted (a front-to-back read does not need it)
          ++r.chunk_index_count_;
          break;
        case 0x07:  // MessageIndex: not needed front to back
        case 0x0E:  // SummaryOffset: likewise
          break;
        default:  // Attachment, Metadata, their indexes, unknown: skip
          ++r.skipped_;
          break;
      }
      pos = end;
    }
  }

 private:
  struct Staged {  // records of one chunk, committed only when the whole chunk is good
    std::vector<McapSchema> schemas;
    std::vector<McapChannel> channels;
    std::vector<McapMessageView> messages;  // views into the chunk's records
    bool has_channel(uint16_t id) const {
      return std::any_of(channels.begin(), channels.end(), [id](const McapChannel& c) { return c.id == id; });
    }
    bool has_schema(uint16_t id) const {
      return std::any_of(schemas.begin(), schemas.end(), [id](const McapSchema& s) { return s.id == id; });
    }
  };

  void deliver(const McapMessageView& m) {
    const McapChannel* c = r_.channel(m.channel_id);
    ++r_.message_count_;
    if (sink_) sink_(r_, *c, r_.schema(c->schema_id), m);
  }

  // Schema, Channel and Message records: the ones that may be at the top level and inside a chunk (spec
  // "Chunk"). With `chunk`, they go into its staging area; `end` is then the chunk's end.
  Status record(Staged* chunk, uint8_t op, std::span<const uint8_t> content, uint64_t pos, uint64_t end) {
    McapLog& r = r_;
    switch (op) {
      case 0x03: {
        auto s = parse_schema(content, pos);
        if (!s) return s.error();
        if (r.schema(s->id) != nullptr || (chunk != nullptr && chunk->has_schema(s->id))) break;
        (chunk != nullptr ? chunk->schemas : r.schemas_).push_back(std::move(*s));
        break;
      }
      case 0x04: {
        auto c = parse_channel(content, pos);
        if (!c) return c.error();
        if (r.channel(c->id) != nullptr || (chunk != nullptr && chunk->has_channel(c->id))) break;
        (chunk != nullptr ? chunk->channels : r.channels_).push_back(std::move(*c));
        break;
      }
      case 0x05: {
        if (r.data_end_) return malformed(pos, "Message (after DataEnd)");
        auto m = parse_message(content, pos, end);
        if (!m) return m.error();
        if (r.channel(m->channel_id) == nullptr && (chunk == nullptr || !chunk->has_channel(m->channel_id))) {
          return make_error(ErrorCode::kParseError, "mcap: message at byte " + std::to_string(pos) +
                                                        " on undeclared channel " + std::to_string(m->channel_id));
        }
        if (chunk != nullptr)
          chunk->messages.push_back(*m);
        else
          deliver(*m);
        break;
      }
      default:  // nothing else belongs in a chunk; skip it as an unknown record
        ++r.skipped_;
        break;
    }
    return {};
  }

  // A bad chunk is a problem, not an error: the file's other chunks are still good (and a CRC exists
  // precisely to detect this).
  Status chunk(std::span<const uint8_t> content, uint64_t pos, uint64_t end) {
    McapLog& r = r_;
    if (r.data_end_) return malformed(pos, "Chunk (after DataEnd)");
    auto h = parse_chunk(content, pos);
    if (!h) return h.error();
    McapChunkInfo info;
    info.offset = pos;
    info.end_offset = end;
    info.message_start_time = h->message_start_time;
    info.message_end_time = h->message_end_time;
    info.compression = h->compression;
    const std::string where = "chunk at byte " + std::to_string(pos) + ": ";
    auto records = chunk_records(*h, scratch_);
    if (!records) {
      r.problems_.push_back(where + records.error().message + " (skipped)");
      return {};
    }
    if (records->size() != h->uncompressed_size) {
      r.problems_.push_back(where + "uncompressed_size " + std::to_string(h->uncompressed_size) +
                            " != records length " + std::to_string(records->size()) + " (skipped)");
      return {};
    }
    if (h->crc != 0) {
      info.crc_checked = true;
      if (const uint32_t got = crc32_update(0, *records); got != h->crc) {
        r.problems_.push_back(where + "CRC mismatch (skipped)");
        return {};
      }
    }
    staged_.schemas.clear();
    staged_.channels.clear();
    staged_.messages.clear();  // keeps its capacity
    for (uint64_t p = 0; p < records->size();) {
      const uint64_t left = records->size() - p;
      uint64_t len = 0;
      if (left >= 9) std::memcpy(&len, records->data() + p + 1, 8);
      if (left < 9 || len > left - 9) {
        r.problems_.push_back(where + "record at offset " + std::to_string(p) + " overruns the chunk (skipped)");
        return {};
      }
      if (Status s = record(&staged_, (*records)[p], records->subspan(p + 9, len), pos, end); !s) {
        r.problems_.push_back(where + s.error().message + " (skipped)");
        return {};
      }
      p += 9 + len;
    }
    info.message_count = staged_.messages.size();
    for (McapSchema& s : staged_.schemas) r.schemas_.push_back(std::move(s));
    for (McapChannel& c : staged_.channels) r.channels_.push_back(std::move(c));
    r.chunks_.push_back(info);
    for (const McapMessageView& m : staged_.messages) deliver(m);
    return {};
  }

  McapLog& r_;
  Source& src_;
  Sink sink_;
  std::vector<uint8_t> buf_, scratch_;  // the current record; a chunk's decompressed records
  Staged staged_;
};

}  // namespace detail

// McapReader's sink: a copy of every message.
Result<McapReader> McapReader::read_all(detail::Source& src) {
  McapReader r;
  std::vector<McapMessage>& out = r.messages_;
  detail::McapParser p(r, src, [&out](const McapLog&, const McapChannel&, const McapSchema*, const McapMessageView& v) {
    out.push_back(
        {v.channel_id, v.sequence, v.log_time_ns, v.publish_time_ns, {v.data.begin(), v.data.end()}, v.end_offset});
  });
  if (Status s = p.run(); !s) return s.error();
  return r;
}

Result<McapReader> McapReader::open(const std::string& path) {
  auto src = detail::FileSource::open(path);
  if (!src) return src.error();
  return read_all(**src);
}

Result<McapReader> McapReader::parse(std::span<const uint8_t> bytes) {
  detail::MemorySource src(bytes);
  return read_all(src);
}

Result<McapLog> McapStream::read(const std::string& path, const MessageFn& on_message) {
  auto src = detail::FileSource::open(path);
  if (!src) return src.error();
  McapLog log;
  detail::McapParser p(log, **src, on_message);
  if (Status s = p.run(); !s) return s.error();
  return log;
}

Result<std::optional<McapStatistics>> McapStream::summary_statistics(const std::string& path) {
  auto opened = detail::FileSource::open(path);
  if (!opened) return opened.error();
  detail::Source& src = **opened;
  // Footer record: opcode, length 20, summary_start u64, summary_offset_start u64, summary_crc u32; then magic.
  constexpr uint64_t kFooter = 1 + 8 + 20;
  const uint64_t size = src.size();
  if (size < 2 * kMagic.size() + kFooter) return std::optional<McapStatistics>{};
  std::vector<uint8_t> buf;
  const uint64_t footer = size - kMagic.size() - kFooter;
  auto tail = src.read(footer, kFooter + kMagic.size(), buf);
  if (!tail) return tail.error();
  uint64_t len = 0, summary_start = 0;
  std::memcpy(&len, tail->data() + 1, 8);
  std::memcpy(&summary_start, tail->data() + 9, 8);
  if ((*tail)[0] != 0x02 || len != 20 || !std::equal(kMagic.begin(), kMagic.end(), tail->begin() + kFooter))
    return std::optional<McapStatistics>{};
  if (summary_start < kMagic.size() || summary_start >= footer) return std::optional<McapStatistics>{};
  for (uint64_t pos = summary_start; footer - pos >= 9;) {
    auto oplen = src.read(pos, 9, buf);
    if (!oplen) return oplen.error();
    const uint8_t op = (*oplen)[0];
    std::memcpy(&len, oplen->data() + 1, 8);
    if (len > footer - pos - 9) break;
    if (op == 0x0B) {
      auto content = src.read(pos + 9, len, buf);
      if (!content) return content.error();
      auto st = detail::parse_statistics(*content, pos);
      if (!st) return st.error();
      return std::optional<McapStatistics>(std::move(*st));
    }
    pos += 9 + len;
  }
  return std::optional<McapStatistics>{};
}

const McapChannel* McapLog::channel(uint16_t id) const {
  for (const McapChannel& c : channels_) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

const McapSchema* McapLog::schema(uint16_t id) const {
  for (const McapSchema& s : schemas_) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

std::vector<McapTopicStats> McapReader::topic_stats() const {
  std::map<uint16_t, McapTopicStats> by_id;
  for (const McapChannel& c : channels()) {
    McapTopicStats& t = by_id[c.id];
    t.channel_id = c.id;
    t.topic = c.topic;
    if (const McapSchema* s = schema(c.schema_id)) t.schema_name = s->name;
  }
  for (const McapMessage& m : messages_) {
    McapTopicStats& t = by_id[m.channel_id];
    if (t.count == 0 || m.log_time_ns < t.first_log_time_ns) t.first_log_time_ns = m.log_time_ns;
    if (t.count == 0 || m.log_time_ns > t.last_log_time_ns) t.last_log_time_ns = m.log_time_ns;
    ++t.count;
  }
  std::vector<McapTopicStats> out;
  for (auto& [id, t] : by_id) out.push_back(std::move(t));
  return out;
}

// --- JSON ---------------------------------------------------------------------------------------------
namespace {

using nlohmann::json;

json j(const msg::Time& t) { return {{"sec", t.sec}, {"nanosec", t.nanosec}}; }
json j(const msg::Header& h) { return {{"stamp", j(h.stamp)}, {"frame_id", h.frame_id}}; }
json j(const msg::Vector3& v) { return {{"x", v.x}, {"y", v.y}, {"z", v.z}}; }
json j(const msg::Point& v) { return {{"x", v.x}, {"y", v.y}, {"z", v.z}}; }
json j(const msg::Quaternion& q) { return {{"x", q.x}, {"y", q.y}, {"z", q.z}, {"w", q.w}}; }
json j(const msg::Pose& p) { return {{"position", j(p.position)}, {"orientation", j(p.orientation)}}; }
// NaN is not JSON: the ControlState fields that may be NaN ("none") print as null.
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

template <typename T, typename F>
Result<json> decode(std::span<const uint8_t> data, F&& to) {
  Result<T> m = deserialize<T>(data);
  if (!m) return m.error();
  return to(*m);
}

Result<json> decode_any(const std::string& type, std::span<const uint8_t> d) {
  if (type == "sensor_msgs/msg/JointState") {
    return decode<msg::JointState>(d, [](const msg::JointState& m) {
      return json{{"header", j(m.header)},
                  {"name", m.name},
                  {"position", m.position},
                  {"velocity", m.velocity},
                  {"effort", m.effort}};
    });
  }
  if (type == "geometry_msgs/msg/WrenchStamped") {
    return decode<msg::WrenchStamped>(d, [](const msg::WrenchStamped& m) {
      return json{{"header", j(m.header)}, {"wrench", {{"force", j(m.wrench.force)}, {"torque", j(m.wrench.torque)}}}};
    });
  }
  if (type == "cellmate_msgs/msg/TaskState") {
    return decode<msg::TaskState>(d, [](const msg::TaskState& m) {
      return json{{"stamp", j(m.stamp)}, {"state", m.state}, {"previous", m.previous}};
    });
  }
  if (type == "cellmate_msgs/msg/SafetyEvent") {
    return decode<msg::SafetyEvent>(d, [](const msg::SafetyEvent& m) {
      return json{{"stamp", j(m.stamp)}, {"kind", m.kind}, {"text", m.text}};
    });
  }
  if (type == "cellmate_msgs/msg/Metric") {
    return decode<msg::Metric>(d, [](const msg::Metric& m) {
      return json{{"stamp", j(m.stamp)}, {"name", m.name}, {"value", m.value}, {"unit", m.unit}};
    });
  }
  if (type == "geometry_msgs/msg/PoseStamped") {
    return decode<msg::PoseStamped>(d, [](const msg::PoseStamped& m) {
      return json{{"header", j(m.header)}, {"pose", j(m.pose)}};
    });
  }
  if (type == "tf2_msgs/msg/TFMessage") {
    return decode<msg::TFMessage>(d, [](const msg::TFMessage& m) {
      json transforms = json::array();
      for (const msg::TransformStamped& t : m.transforms)
        transforms.push_back(
            {{"header", j(t.header)},
             {"child_frame_id", t.child_frame_id},
             {"transform", {{"translation", j(t.transform.translation)}, {"rotation", j(t.transform.rotation)}}}});
      return json{{"transforms", std::move(transforms)}};
    });
  }
  if (type == "cellmate_msgs/msg/ControlState") {
    return decode<msg::ControlState>(d, [](const msg::ControlState& m) {
      return json{{"header", j(m.header)},
                  {"stiffness", m.stiffness},
                  {"damping", m.damping},
                  {"separation", num(m.separation)},
                  {"protective_distance", num(m.protective_distance)},
                  {"speed_scale", num(m.speed_scale)},
                  {"separation_true", num(m.separation_true)},
                  {"warning_distance", num(m.warning_distance)}};
    });
  }
  // Grids and images: the metadata and a summary, not the cells or pixels (a line per message stays readable).
  if (type == "nav_msgs/msg/OccupancyGrid") {
    return decode<msg::OccupancyGrid>(d, [](const msg::OccupancyGrid& m) {
      long unknown = 0, occupied = 0;  // occupied: ≥ 50 of 100
      for (int8_t c : m.data) unknown += c < 0, occupied += c >= 50;
      return json{{"header", j(m.header)},
                  {"info",
                   {{"resolution", m.info.resolution},
                    {"width", m.info.width},
                    {"height", m.info.height},
                    {"origin", j(m.info.origin)}}},
                  {"cells", m.data.size()},
                  {"cells_unknown", unknown},
                  {"cells_occupied", occupied}};
    });
  }
  if (type == "sensor_msgs/msg/Image") {
    return decode<msg::Image>(d, [](const msg::Image& m) {
      return json{{"header", j(m.header)},  {"height", m.height}, {"width", m.width},
                  {"encoding", m.encoding}, {"step", m.step},     {"bytes", m.data.size()}};
    });
  }
  if (type == "visualization_msgs/msg/MarkerArray") {
    return decode<msg::MarkerArray>(d, [](const msg::MarkerArray& m) {
      json markers = json::array();
      for (const msg::Marker& k : m.markers)
        markers.push_back({{"ns", k.ns},
                           {"id", k.id},
                           {"type", k.type},
                           {"action", k.action},
                           {"frame_id", k.header.frame_id},
                           {"pose", j(k.pose)},
                           {"scale", j(k.scale)},
                           {"points", k.points.size()},
                           {"text", k.text},
                           {"mesh_resource", k.mesh_resource}});
      return json{{"markers", std::move(markers)}};
    });
  }
  if (type == "sensor_msgs/msg/CameraInfo") {
    return decode<msg::CameraInfo>(d, [](const msg::CameraInfo& m) {
      return json{{"header", j(m.header)},
                  {"height", m.height},
                  {"width", m.width},
                  {"distortion_model", m.distortion_model},
                  {"d", m.d},
                  {"k", std::vector<double>(m.k, m.k + 9)},
                  {"r", std::vector<double>(m.r, m.r + 9)},
                  {"p", std::vector<double>(m.p, m.p + 12)}};
    });
  }
  if (type == "rcl_interfaces/msg/Log") {
    return decode<msg::Log>(d, [](const msg::Log& m) {
      return json{{"stamp", j(m.stamp)}, {"level", m.level}, {"name", m.name}, {"msg", m.msg}};
    });
  }
  if (type == "rosgraph_msgs/msg/Clock") {
    return decode<msg::Clock>(d, [](const msg::Clock& m) { return json{{"clock", j(m.clock)}}; });
  }
  if (type == "std_msgs/msg/String") {
    return decode<msg::String>(d, [](const msg::String& m) { return json{{"data", m.data}}; });
  }
  return make_error(ErrorCode::kNotFound, "no JSON decoder for message type '" + type + "'");
}

std::string dump(const json& v) {
  // Replace invalid UTF-8 rather than throw: strings come from files.
  return v.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace

Result<std::string> cdr_to_json(const std::string& schema_name, std::span<const uint8_t> data) {
  Result<json> v = decode_any(schema_name, data);
  if (!v) return v.error();
  return dump(*v);
}

Result<std::string> McapReader::to_json_line(const McapMessage& m) const {
  const McapChannel* c = channel(m.channel_id);
  const McapSchema* s = c != nullptr ? schema(c->schema_id) : nullptr;
  if (s == nullptr) return make_error(ErrorCode::kNotFound, "mcap: message has no schema");
  if (c->message_encoding != "cdr") {
    return make_error(ErrorCode::kInvalidArgument, "mcap: message encoding '" + c->message_encoding + "' is not cdr");
  }
  Result<json> v = decode_any(s->name, m.data);
  if (!v) return v.error();
  json line = {{"topic", c->topic},
               {"log_time_ns", m.log_time_ns},
               {"publish_time_ns", m.publish_time_ns},
               {"sequence", m.sequence},
               {"type", s->name},
               {"msg", std::move(*v)}};
  return dump(line);
}

}  // namespace cellmate::io

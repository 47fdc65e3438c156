#include "slung/io/mcap_read.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <cstring>
#include <map>

#include "slung/io/mcap_format.hpp"

namespace slung::io {

namespace {

using namespace mcap;

const char* record_name(std::uint8_t op) {
  switch (op) {
    case kHeader:
      return "Header";
    case kFooter:
      return "Footer";
    case kSchema:
      return "Schema";
    case kChannel:
      return "Channel";
    case kMessage:
      return "Message";
    case kChunk:
      return "Chunk";
    case kMessageIndex:
      return "MessageIndex";
    case kChunkIndex:
      return "ChunkIndex";
    case kAttachment:
      return "Attachment";
    case kAttachmentIndex:
      return "AttachmentIndex";
    case kStatistics:
      return "Statistics";
    case kMetadata:
      return "Metadata";
    case kMetadataIndex:
      return "MetadataIndex";
    case kSummaryOffset:
      return "SummaryOffset";
    case kDataEnd:
      return "DataEnd";
    default:
      return "record";
  }
}

std::uint64_t le(const std::uint8_t* p, int n) {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// where a record is: in the file, or in a chunk's uncompressed data
struct Where {
  const std::string* file;
  bool in_chunk = false;
  std::uint64_t chunk_offset = 0;  // the chunk record's offset in the file
  std::string at(std::uint64_t offset) const {
    std::string s = *file;
    s.append(": byte ").append(std::to_string(offset));
    if (in_chunk)
      s.append(" of the records of the chunk at byte ").append(std::to_string(chunk_offset));
    return s;
  }
};

[[noreturn]] void fail(const Where& w, std::uint64_t offset, const std::string& why) {
  throw McapError(w.at(offset) + ": " + why);
}

// bounds-checked little-endian reads over one record's content
struct Cursor {
  std::span<const std::uint8_t> b;
  std::uint64_t base;  // the content's offset (file or chunk data)
  const Where& w;
  const char* record;
  std::size_t pos = 0;

  [[noreturn]] void bad(const std::string& why) const {
    fail(w, base + pos, std::string(record) + " record: " + why);
  }
  void need(std::uint64_t n, const char* what) const {
    if (n > b.size() - pos)
      bad(std::string(what) + " of " + std::to_string(n) + " bytes runs past the record's end (" +
          std::to_string(b.size() - pos) + " bytes left)");
  }
  std::uint64_t uint(int n, const char* what) {
    need(static_cast<std::uint64_t>(n), what);
    const std::uint64_t v = le(b.data() + pos, n);
    pos += static_cast<std::size_t>(n);
    return v;
  }
  std::uint8_t u8(const char* what) { return static_cast<std::uint8_t>(uint(1, what)); }
  std::uint16_t u16(const char* what) { return static_cast<std::uint16_t>(uint(2, what)); }
  std::uint32_t u32(const char* what) { return static_cast<std::uint32_t>(uint(4, what)); }
  std::uint64_t u64(const char* what) { return uint(8, what); }
  std::span<const std::uint8_t> bytes(std::uint64_t n, const char* what) {
    need(n, what);
    const auto s = b.subspan(pos, static_cast<std::size_t>(n));
    pos += static_cast<std::size_t>(n);
    return s;
  }
  std::string str(const char* what) {
    const std::uint32_t n = u32(what);
    const auto s = bytes(n, what);
    return std::string(reinterpret_cast<const char*>(s.data()), s.size());
  }
  // a map (uint32 byte length, then its entries), each entry read by f(Cursor&)
  template <typename F>
  void map(const char* what, F f) {
    const std::uint32_t n = u32(what);
    const std::uint64_t start = base + pos;
    Cursor m{bytes(n, what), start, w, record};
    while (m.pos < m.b.size()) f(m);
  }
};

class Reader {
 public:
  Reader(std::span<const std::uint8_t> file, const std::string& name, const McapVisitor& v,
         const McapOptions& o)
      : file_(file), name_(name), v_(v), o_(o), channel_slot_(65536, -1) {}

  McapSummary run() {
    const Where top{&name_};
    if (!file_.empty() && file_.size() < kMagicSize &&
        std::memcmp(file_.data(), kMagic, file_.size()) == 0)
      fail(top, file_.size(), "the file is cut short inside its magic");
    if (!is_mcap(file_)) fail(top, 0, "not an MCAP file (no magic \\x89MCAP0\\r\\n at its start)");
    std::size_t pos = kMagicSize;
    bool first = true;
    while (true) {
      const std::size_t left = file_.size() - pos;
      if (left == 0) {
        s_.notes.push_back("the file ends at byte " + std::to_string(pos) +
                           " without its footer (cut short?): read up to there");
        break;
      }
      if (left < 9) {
        s_.notes.push_back("the file is cut short at byte " + std::to_string(pos) +
                           " inside a record's opcode and length: read up to there");
        break;
      }
      const std::uint8_t op = file_[pos];
      const std::uint64_t len = le(file_.data() + pos + 1, 8);
      if (len > left - 9) {
        s_.notes.push_back("the file is cut short at byte " + std::to_string(pos) + ": its " +
                           record_name(op) + " record (opcode 0x" + hex(op) + ") of " +
                           std::to_string(len) + " bytes runs past the end of the file (" +
                           std::to_string(left - 9) + " bytes left): read up to there");
        break;
      }
      if (first && op != kHeader) fail(top, pos, "the first record is not a Header");
      first = false;
      const auto content = file_.subspan(pos + 9, static_cast<std::size_t>(len));
      if (op == kDataEnd && o_.check_crcs) data_end_crc(pos, content);
      if (op == kFooter) {
        footer(pos, content);
        break;
      }
      record(op, content, pos, top);
      pos += 9 + static_cast<std::size_t>(len);
    }
    return std::move(s_);
  }

 private:
  static std::string hex(std::uint8_t op) {
    const char* d = "0123456789abcdef";
    return std::string{d[op >> 4], d[op & 15]};
  }

  void data_end_crc(std::size_t pos, std::span<const std::uint8_t> content) {
    const Where top{&name_};
    Cursor c{content, pos + 9, top, "DataEnd"};
    const std::uint32_t want = c.u32("the data section CRC");
    if (want == 0) return;
    const std::uint32_t got = ~crc_update(0xFFFFFFFFU, file_.data(), pos);
    if (got != want)
      fail(top, pos,
           "DataEnd record: the data section's CRC is " + std::to_string(got) +
               ", the record says " + std::to_string(want));
  }

  void footer(std::size_t pos, std::span<const std::uint8_t> content) {
    const Where top{&name_};
    Cursor c{content, pos + 9, top, "Footer"};
    const std::uint64_t summary_start = c.u64("the summary start");
    c.u64("the summary offset start");
    const std::uint32_t crc = c.u32("the summary CRC");
    const std::size_t end = pos + 9 + content.size();
    if (file_.size() - end < kMagicSize) {
      s_.notes.push_back("the file is cut short in its closing magic at byte " +
                         std::to_string(end));
      return;
    }
    if (std::memcmp(file_.data() + end, kMagic, kMagicSize) != 0)
      fail(top, end, "the footer is not followed by the closing magic");
    if (file_.size() - end > kMagicSize)
      fail(top, end + kMagicSize,
           std::to_string(file_.size() - end - kMagicSize) + " bytes after the closing magic");
    if (o_.check_crcs && crc != 0 && summary_start != 0) {
      if (summary_start > pos)
        fail(top, pos + 9,
             "Footer record: the summary start " + std::to_string(summary_start) +
                 " lies after the footer");
      const std::size_t from = static_cast<std::size_t>(summary_start);
      const std::uint32_t got = ~crc_update(0xFFFFFFFFU, file_.data() + from, pos + 9 + 16 - from);
      if (got != crc)
        fail(top, pos,
             "Footer record: the summary's CRC is " + std::to_string(got) + ", the footer says " +
                 std::to_string(crc));
    }
    s_.complete = true;
  }

  // the records of a data span (the file's data section one at a time, or a chunk's)
  void records(std::span<const std::uint8_t> data, const Where& w) {
    std::size_t pos = 0;
    while (pos < data.size()) {
      const std::size_t left = data.size() - pos;
      if (left < 9)
        fail(w, pos,
             "a record's opcode and length (9 bytes) run past the chunk's end (" +
                 std::to_string(left) + " bytes left)");
      const std::uint8_t op = data[pos];
      const std::uint64_t len = le(data.data() + pos + 1, 8);
      if (len > left - 9)
        fail(w, pos,
             std::string(record_name(op)) + " record of " + std::to_string(len) +
                 " bytes runs past the chunk's end (" + std::to_string(left - 9) + " bytes left)");
      if (op != kSchema && op != kChannel && op != kMessage && op <= kDataEnd)
        fail(w, pos, std::string("a ") + record_name(op) + " record inside a chunk");
      record(op, data.subspan(pos + 9, static_cast<std::size_t>(len)), pos, w);
      pos += 9 + static_cast<std::size_t>(len);
    }
  }

  void record(std::uint8_t op, std::span<const std::uint8_t> content, std::uint64_t offset,
              const Where& w) {
    ++s_.records;
    Cursor c{content, offset + 9, w, record_name(op)};
    switch (op) {
      case kHeader:
        if (s_.records > 1) c.bad("a second Header");
        s_.profile = c.str("the profile");
        s_.library = c.str("the library");
        break;
      case kSchema:
        schema(c, offset);
        break;
      case kChannel:
        channel(c, offset);
        break;
      case kMessage:
        message(c, offset, w);
        break;
      case kChunk:
        chunk(c, offset);
        break;
      case kMessageIndex: {
        c.u16("the channel id");
        const std::uint32_t n = c.u32("the records");
        if (n % 16 != 0) c.bad("an index of " + std::to_string(n) + " bytes, not pairs of 16");
        c.bytes(n, "the records");
        break;
      }
      case kChunkIndex:
        for (const char* f : {"the message start time", "the message end time",
                              "the chunk start offset", "the chunk length"})
          c.u64(f);
        c.map("the message index offsets", [](Cursor& m) {
          m.u16("a channel id");
          m.u64("a message index offset");
        });
        c.u64("the message index length");
        c.str("the compression");
        c.u64("the compressed size");
        c.u64("the uncompressed size");
        break;
      case kAttachment: {
        const std::size_t from = c.pos;
        c.u64("the log time");
        c.u64("the create time");
        c.str("the name");
        c.str("the media type");
        c.bytes(c.u64("the data length"), "the data");
        const std::size_t to = c.pos;
        const std::uint32_t crc = c.u32("the CRC");
        if (o_.check_crcs && crc != 0) {
          const std::uint32_t got = ~crc_update(0xFFFFFFFFU, content.data() + from, to - from);
          if (got != crc)
            c.bad("the attachment's CRC is " + std::to_string(got) + ", the record says " +
                  std::to_string(crc));
        }
        break;
      }
      case kAttachmentIndex:
        for (const char* f :
             {"the offset", "the length", "the log time", "the create time", "the data size"})
          c.u64(f);
        c.str("the name");
        c.str("the media type");
        break;
      case kStatistics:
        c.u64("the message count");
        c.u16("the schema count");
        for (const char* f :
             {"the channel count", "the attachment count", "the metadata count", "the chunk count"})
          c.u32(f);
        c.u64("the message start time");
        c.u64("the message end time");
        c.map("the channel message counts", [](Cursor& m) {
          m.u16("a channel id");
          m.u64("a message count");
        });
        break;
      case kMetadata: {
        const std::string name = c.str("the name");
        c.map("the metadata", [&](Cursor& m) {
          std::string k = m.str("a key");
          std::string v = m.str("a value");
          if (s_.metadata.size() < 1000) s_.metadata.emplace_back(name + "." + k, std::move(v));
        });
        break;
      }
      case kMetadataIndex:
        c.u64("the offset");
        c.u64("the length");
        c.str("the name");
        break;
      case kSummaryOffset:
        c.u8("the group opcode");
        c.u64("the group start");
        c.u64("the group length");
        break;
      case kDataEnd:
        c.u32("the data section CRC");
        break;
      default:  // the spec: skip what is not known
        if (s_.unknown_records++ == 0)
          s_.notes.push_back(w.at(offset) + ": a record of unknown opcode 0x" + hex(op) +
                             " skipped (the first; see unknown_records for the count)");
        break;
    }
  }

  void schema(Cursor& c, std::uint64_t offset) {
    McapSchema sc;
    sc.id = c.u16("the schema id");
    sc.name = c.str("the name");
    sc.encoding = c.str("the encoding");
    sc.data = c.bytes(c.u32("the data"), "the data");
    if (sc.id == 0) fail(c.w, offset, "Schema record: schema id 0 (reserved for none)");
    std::string data(reinterpret_cast<const char*>(sc.data.data()), sc.data.size());
    const auto it = schemas_.find(sc.id);
    if (it != schemas_.end()) {
      if (it->second.name != sc.name || it->second.encoding != sc.encoding ||
          it->second.data != data)
        fail(c.w, offset,
             "Schema record: schema " + std::to_string(sc.id) + " redefined differently");
      return;
    }
    schemas_[sc.id] = Known{sc.name, sc.encoding, std::move(data)};
    if (v_.schema) v_.schema(sc);
  }

  void channel(Cursor& c, std::uint64_t offset) {
    McapChannel ch;
    ch.id = c.u16("the channel id");
    ch.schema_id = c.u16("the schema id");
    ch.topic = c.str("the topic");
    ch.message_encoding = c.str("the message encoding");
    c.map("the metadata", [](Cursor& m) {
      m.str("a key");
      m.str("a value");
    });
    if (ch.schema_id != 0) {
      const auto it = schemas_.find(ch.schema_id);
      if (it == schemas_.end())
        fail(c.w, offset,
             "Channel record: channel " + std::to_string(ch.id) + " (" + ch.topic +
                 ") names schema " + std::to_string(ch.schema_id) + ", not declared before it");
      ch.schema_name = it->second.name;
      ch.schema_encoding = it->second.encoding;
    }
    const int slot = channel_slot_[ch.id];
    if (slot >= 0) {
      const McapChannel& old = channels_[static_cast<std::size_t>(slot)];
      if (old.schema_id != ch.schema_id || old.topic != ch.topic ||
          old.message_encoding != ch.message_encoding)
        fail(c.w, offset,
             "Channel record: channel " + std::to_string(ch.id) + " redefined differently");
      return;
    }
    channel_slot_[ch.id] = static_cast<int>(channels_.size());
    channels_.push_back(ch);
    if (v_.channel) v_.channel(ch);
  }

  void message(Cursor& c, std::uint64_t offset, const Where& w) {
    McapMessage m;
    m.channel_id = c.u16("the channel id");
    m.sequence = c.u32("the sequence");
    m.log_time = c.u64("the log time");
    m.publish_time = c.u64("the publish time");
    m.data = c.b.subspan(c.pos);
    m.offset = offset;
    m.in_chunk = w.in_chunk;
    m.chunk_offset = w.chunk_offset;
    const int slot = channel_slot_[m.channel_id];
    if (slot < 0)
      fail(
          w, offset,
          "Message record on channel " + std::to_string(m.channel_id) + ", not declared before it");
    ++s_.messages;
    if (v_.message) v_.message(channels_[static_cast<std::size_t>(slot)], m);
  }

  void chunk(Cursor& c, std::uint64_t offset) {
    ++s_.chunks;
    c.u64("the message start time");
    c.u64("the message end time");
    const std::uint64_t size = c.u64("the uncompressed size");
    const std::uint32_t crc = c.u32("the uncompressed CRC");
    const std::string compression = c.str("the compression");
    const std::uint64_t stored = c.u64("the records length");
    if (stored != c.b.size() - c.pos)
      c.bad("the records length " + std::to_string(stored) + " disagrees with the record's (" +
            std::to_string(c.b.size() - c.pos) + " bytes left)");
    const auto records_bytes = c.bytes(stored, "the records");
    if (size > o_.max_chunk_bytes)
      c.bad("the chunk declares " + std::to_string(size) +
            " bytes uncompressed, more than the cap of " + std::to_string(o_.max_chunk_bytes) +
            " (a decompression bomb?)");
    if (!compression.empty()) {
      expanded_ += size;
      const std::uint64_t cap =
          std::max<std::uint64_t>(o_.max_chunk_bytes, o_.max_expansion * file_.size());
      if (expanded_ > cap)
        c.bad("the chunks decompress to more than " + std::to_string(cap) + " bytes, " +
              std::to_string(o_.max_expansion) + " times the file's size (a decompression bomb?)");
    }
    std::span<const std::uint8_t> data;
    if (compression.empty()) {
      if (size != stored)
        c.bad("an uncompressed chunk of " + std::to_string(stored) + " bytes declares " +
              std::to_string(size));
      data = records_bytes;
    } else if (compression == "zstd") {
      // the first frame's own content size, where it says one, before any memory is taken: a
      // first frame larger than the whole declared size is a lie
      const unsigned long long framed =
          ZSTD_getFrameContentSize(records_bytes.data(), records_bytes.size());
      if (framed != ZSTD_CONTENTSIZE_UNKNOWN && framed != ZSTD_CONTENTSIZE_ERROR && framed > size)
        c.bad("the zstd frame holds " + std::to_string(framed) + " bytes, more than the declared " +
              std::to_string(size));
      buffer_.resize(static_cast<std::size_t>(size));
      const std::size_t got = ZSTD_decompress(buffer_.data(), buffer_.size(), records_bytes.data(),
                                              records_bytes.size());
      if (ZSTD_isError(got))
        c.bad(std::string("zstd: ") + ZSTD_getErrorName(got) + " (declared " +
              std::to_string(size) + " bytes uncompressed)");
      if (got != size)
        c.bad("the zstd data decompresses to " + std::to_string(got) + " bytes, not the declared " +
              std::to_string(size));
      data = std::span<const std::uint8_t>(buffer_.data(), got);
    } else if (compression == "lz4") {
      data = lz4(c, records_bytes, size);
    } else {
      c.bad("compression '" + compression + "' is not read (only none, zstd and lz4 are)");
    }
    if (o_.check_crcs && crc != 0) {
      const std::uint32_t got = ~crc_update(0xFFFFFFFFU, data.data(), data.size());
      if (got != crc)
        c.bad("the chunk's uncompressed CRC is " + std::to_string(got) + ", the record says " +
              std::to_string(crc));
    }
    records(data, Where{&name_, true, offset});
  }

  // an LZ4 frame (or frames) into the buffer, never past the declared size
  std::span<const std::uint8_t> lz4(Cursor& c, std::span<const std::uint8_t> in,
                                    std::uint64_t size) {
    buffer_.resize(static_cast<std::size_t>(size));
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)))
      c.bad("lz4: no decompression context");
    struct Free {
      LZ4F_dctx* ctx;
      ~Free() { LZ4F_freeDecompressionContext(ctx); }
    } free_ctx{ctx};
    std::size_t read = 0, written = 0, hint = in.empty() ? 0 : 1;
    while (read < in.size()) {
      std::size_t src = in.size() - read, dst = buffer_.size() - written;
      hint = LZ4F_decompress(ctx, buffer_.data() + written, &dst, in.data() + read, &src, nullptr);
      if (LZ4F_isError(hint))
        c.bad(std::string("lz4: ") + LZ4F_getErrorName(hint) + " (declared " +
              std::to_string(size) + " bytes uncompressed)");
      read += src;
      written += dst;
      if (src == 0 && dst == 0)  // no progress: the output is full
        c.bad("the lz4 data decompresses to more than the declared " + std::to_string(size) +
              " bytes");
    }
    if (hint != 0) c.bad("the lz4 data ends inside its frame");
    if (written != size)
      c.bad("the lz4 data decompresses to " + std::to_string(written) +
            " bytes, not the declared " + std::to_string(size));
    return {buffer_.data(), written};
  }

  struct Known {
    std::string name, encoding, data;
  };

  std::span<const std::uint8_t> file_;
  const std::string& name_;
  const McapVisitor& v_;
  const McapOptions& o_;
  McapSummary s_;
  std::map<std::uint16_t, Known> schemas_;
  std::vector<int> channel_slot_;
  std::vector<McapChannel> channels_;
  std::vector<std::uint8_t> buffer_;  // one decompressed chunk
  std::uint64_t expanded_ = 0;        // what the compressed chunks declared so far [bytes]
};

}  // namespace

bool is_mcap(std::span<const std::uint8_t> b) {
  return b.size() >= kMagicSize && std::memcmp(b.data(), kMagic, kMagicSize) == 0;
}

McapSummary read_mcap(std::span<const std::uint8_t> bytes, const std::string& name,
                      const McapVisitor& visitor, const McapOptions& options) {
  return Reader(bytes, name, visitor, options).run();
}

}  // namespace slung::io

// The ULog reader (io/ulog.hpp), written from the format's specification.
#include "slung/io/ulog.hpp"

#include <algorithm>
#include <cstring>
#include <memory>
#include <set>
#include <sstream>

namespace slung::io {

namespace {

constexpr std::uint8_t kMagic[7] = {0x55, 0x4C, 0x6F, 0x67, 0x01, 0x12, 0x35};
constexpr std::uint8_t kSync[8] = {0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12};
constexpr std::size_t kHeader = 16;
constexpr std::size_t kMaxBody = 65535;         // a message's size is a uint16
constexpr std::size_t kMaxData = kMaxBody - 2;  // a D message's data after its msg_id
constexpr int kMaxDepth = 32;                   // nested formats
constexpr std::size_t kKeep = 10000;            // strings and dropouts kept

enum class Kind : std::uint8_t { U8, I8, U16, I16, U32, I32, U64, I64, F32, F64, Bool, Char };

struct Primitive {
  const char* name;
  Kind kind;
  int size;
};
constexpr Primitive kPrimitives[] = {
    {"uint8_t", Kind::U8, 1},   {"int8_t", Kind::I8, 1},    {"uint16_t", Kind::U16, 2},
    {"int16_t", Kind::I16, 2},  {"uint32_t", Kind::U32, 4}, {"int32_t", Kind::I32, 4},
    {"uint64_t", Kind::U64, 8}, {"int64_t", Kind::I64, 8},  {"float", Kind::F32, 4},
    {"double", Kind::F64, 8},   {"bool", Kind::Bool, 1},    {"char", Kind::Char, 1}};

const Primitive* primitive(const std::string& type) {
  for (const Primitive& p : kPrimitives)
    if (type == p.name) return &p;
  return nullptr;
}

template <typename T>
T get(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

double number(Kind k, const std::uint8_t* p) {
  switch (k) {
    case Kind::U8:
    case Kind::Char:
      return p[0];
    case Kind::I8:
      return get<std::int8_t>(p);
    case Kind::U16:
      return get<std::uint16_t>(p);
    case Kind::I16:
      return get<std::int16_t>(p);
    case Kind::U32:
      return get<std::uint32_t>(p);
    case Kind::I32:
      return get<std::int32_t>(p);
    case Kind::U64:
      return static_cast<double>(get<std::uint64_t>(p));
    case Kind::I64:
      return static_cast<double>(get<std::int64_t>(p));
    case Kind::F32:
      return get<float>(p);
    case Kind::F64:
      return get<double>(p);
    case Kind::Bool:
      return p[0] != 0 ? 1.0 : 0.0;
  }
  return 0.0;
}

std::string text_of(const std::uint8_t* p, std::size_t n) {
  std::size_t len = 0;
  while (len < n && p[len] != 0) ++len;  // strings are not terminated, but may be padded
  return std::string(reinterpret_cast<const char*>(p), len);
}

bool is_padding(const std::string& name) { return name.rfind("_padding", 0) == 0; }

// "float[4]" -> ("float", 4); ("", -1) when malformed
std::pair<std::string, int> split_array(const std::string& type) {
  const std::size_t open = type.find('[');
  if (open == std::string::npos) return {type, 0};
  if (open == 0 || type.back() != ']' || type.size() < open + 3) return {"", -1};
  long n = 0;
  for (std::size_t i = open + 1; i + 1 < type.size(); ++i) {
    if (type[i] < '0' || type[i] > '9') return {"", -1};
    n = n * 10 + (type[i] - '0');
    if (n > static_cast<long>(kMaxBody)) return {"", -2};
  }
  if (n == 0) return {"", -1};
  return {type.substr(0, open), static_cast<int>(n)};
}

// A subscribed format laid out: every numeric and char leaf with its byte offset.
struct Leaf {
  std::uint32_t offset;
  Kind kind;
};
struct TextLeaf {
  std::uint32_t offset;
  std::uint32_t length;
};
struct Layout {
  std::size_t size = 0;      // the whole format [bytes]
  std::size_t min_size = 0;  // without its trailing padding (which a logger may leave out)
  int timestamp = -1;        // the offset of the top-level uint64_t timestamp
  std::vector<Leaf> leaves;
  std::vector<std::string> columns;
  std::vector<TextLeaf> text_leaves;
  std::vector<std::string> text_columns;
};

struct Active {
  int layout = -1;  // index into layouts
  int topic = -1;   // index into log.topics; -1: not wanted
  bool removed = false;
  std::vector<std::uint32_t> leaves, text_leaves;  // the layout's leaves the topic keeps
};

class Parser {
 public:
  Parser(std::span<const std::uint8_t> bytes, const std::string& name,
         const std::vector<UlogWanted>& wanted)
      : b_(bytes), wanted_(wanted) {
    log_.name = name;
  }

  UlogLog run();

 private:
  [[noreturn]] void fail(std::size_t offset, const std::string& what) const {
    throw UlogError(std::string(log_.name)
                        .append(": byte ")
                        .append(std::to_string(offset))
                        .append(": ")
                        .append(what));
  }
  void note(std::size_t offset, const std::string& what) {
    log_.notes.push_back(
        std::string("byte ").append(std::to_string(offset)).append(": ").append(what));
  }
  // the request for a topic and instance (nullptr: not wanted; an empty request: all of it)
  const UlogWanted* wanted(const std::string& name, int multi_id) const {
    static const UlogWanted kAll;
    if (wanted_.empty()) return &kAll;
    for (const UlogWanted& w : wanted_)
      if (w.name == name && (w.multi_id < 0 || w.multi_id == multi_id)) return &w;
    return nullptr;
  }

  void message(char type, std::size_t at, const std::uint8_t* p, std::size_t n);
  void flag_bits(std::size_t at, const std::uint8_t* p, std::size_t n);
  void format(std::size_t at, const std::uint8_t* p, std::size_t n);
  void info(std::size_t at, const std::uint8_t* p, std::size_t n, bool multi);
  void parameter(std::size_t at, const std::uint8_t* p, std::size_t n, bool defaults);
  void subscribe(std::size_t at, const std::uint8_t* p, std::size_t n);
  void data(std::size_t at, const std::uint8_t* p, std::size_t n);
  void need(std::size_t at, char type, std::size_t n, std::size_t least) const {
    if (n < least)
      fail(at, std::string("a '")
                   .append(1, type)
                   .append("' message of ")
                   .append(std::to_string(n))
                   .append(" bytes (it needs at least ")
                   .append(std::to_string(least))
                   .append(")"));
  }
  // the key of I, M, P, Q: "type name"
  std::pair<std::string, std::string> key(std::size_t at, const std::string& k) const {
    const std::size_t space = k.find(' ');
    if (space == std::string::npos || space == 0 || space + 1 >= k.size())
      fail(at, "the key '" + k + "' is not 'type name'");
    return {k.substr(0, space), k.substr(space + 1)};
  }
  std::size_t size_of(std::size_t at, const std::string& format, int depth,
                      std::set<std::string>& visiting);
  void flatten(const std::string& format, const std::string& prefix, std::size_t base, Layout& out);
  int layout_of(std::size_t at, const std::string& format);
  void check_all_formats(std::size_t at);

  std::span<const std::uint8_t> b_;
  const std::vector<UlogWanted>& wanted_;
  UlogLog log_;
  std::map<std::string, std::size_t> sizes_;  // the formats sized (all their types known)
  std::map<std::string, int> layout_index_;
  std::vector<Layout> layouts_;
  std::vector<Active> active_ = std::vector<Active>(65536);
  bool in_data_ = false;
  double last_t_ = 0.0;
  std::map<int, std::pair<std::size_t, std::size_t>> unknown_;  // type -> (count, first)
  std::size_t bad_sync_ = 0;
  std::size_t odd_info_ = 0, odd_info_at_ = 0;  // information of a type it does not know
};

void Parser::flag_bits(std::size_t at, const std::uint8_t* p, std::size_t n) {
  if (log_.message_count != 0) fail(at, "a flag bits message ('B') that is not the first");
  need(at, 'B', n, 40);
  std::memcpy(log_.compat_flags.data(), p, 8);
  std::memcpy(log_.incompat_flags.data(), p + 8, 8);
  // incompat_flags[0] bit 0: data appended; any other bit: a file this reader cannot read
  for (int i = 0; i < 8; ++i) {
    const std::uint8_t unknown = i == 0 ? (p[8] & 0xFE) : p[8 + i];
    if (unknown != 0)
      fail(at, std::string("incompatible flag bits it does not know (incompat_flags[")
                   .append(std::to_string(i))
                   .append("] = ")
                   .append(std::to_string(p[8 + i]))
                   .append(")"));
  }
  const bool appended = (p[8] & 1) != 0;
  std::uint64_t last = 0;
  for (int i = 0; i < 3; ++i) {
    const std::uint64_t off = get<std::uint64_t>(p + 16 + 8 * i);
    if (off == 0) continue;
    if (!appended) {
      note(at, "appended offsets without the appended-data flag: ignored");
      log_.appended_offsets.clear();
      return;
    }
    if (off <= last || off < kHeader + 3 + n)
      fail(at, "appended offset " + std::to_string(off) +
                   " before the data or not after the one before it");
    last = off;
    if (off > b_.size()) {
      note(at, "the appended data at byte " + std::to_string(off) +
                   " is beyond the end of the file (" + std::to_string(b_.size()) +
                   " bytes): left out");
      continue;
    }
    log_.appended_offsets.push_back(off);
  }
}

void Parser::format(std::size_t at, const std::uint8_t* p, std::size_t n) {
  const std::string s(reinterpret_cast<const char*>(p), n);
  const std::size_t colon = s.find(':');
  if (colon == std::string::npos || colon == 0)
    fail(at, "a format ('F') that is not 'name:fields'");
  UlogFormat f;
  f.name = s.substr(0, colon);
  std::set<std::string> names;
  std::size_t i = colon + 1;
  while (i < s.size()) {
    std::size_t semi = s.find(';', i);
    if (semi == std::string::npos) semi = s.size();
    const std::string field = s.substr(i, semi - i);
    i = semi + 1;
    if (field.empty()) continue;
    const std::size_t space = field.find(' ');
    if (space == std::string::npos || space == 0 || space + 1 >= field.size() ||
        field.find(' ', space + 1) != std::string::npos)
      fail(at, "format '" + f.name + "': the field '" + field + "' is not 'type name'");
    UlogField u;
    const auto [type, count] = split_array(field.substr(0, space));
    if (count == -2)
      fail(at, "format '" + f.name + "': the array '" + field + "' is longer than any message");
    if (count < 0) fail(at, "format '" + f.name + "': the type of '" + field + "' is malformed");
    u.type = type;
    u.array = count;
    u.name = field.substr(space + 1);
    if (!names.insert(u.name).second)
      fail(at, "format '" + f.name + "': the field '" + u.name + "' twice");
    f.fields.push_back(std::move(u));
  }
  if (f.fields.empty()) fail(at, "format '" + f.name + "' has no fields");
  if (log_.formats.count(f.name)) fail(at, "format '" + f.name + "' defined twice");
  log_.formats.emplace(f.name, std::move(f));
}

// The size of a format, every type in it known, no format inside itself, within a message.
std::size_t Parser::size_of(std::size_t at, const std::string& name, int depth,
                            std::set<std::string>& visiting) {
  const auto done = sizes_.find(name);
  if (done != sizes_.end()) return done->second;
  const auto it = log_.formats.find(name);
  if (it == log_.formats.end()) fail(at, "no format '" + name + "' defined");
  if (depth > kMaxDepth || !visiting.insert(name).second)
    fail(at, "format '" + name + "' contains itself");
  std::size_t size = 0;
  for (const UlogField& f : it->second.fields) {
    std::size_t one = 0;
    if (const Primitive* p = primitive(f.type)) {
      one = static_cast<std::size_t>(p->size);
    } else {
      if (!log_.formats.count(f.type))
        fail(at, "format '" + name + "': the field '" + f.name + "' has the unknown type '" +
                     f.type + "'");
      one = size_of(at, f.type, depth + 1, visiting);
    }
    size += one * static_cast<std::size_t>(std::max(f.array, 1));
    if (size > kMaxData)
      fail(at, "format '" + name + "' is larger than any message (over " +
                   std::to_string(kMaxData) + " bytes)");
  }
  visiting.erase(name);
  sizes_[name] = size;
  return size;
}

void Parser::flatten(const std::string& name, const std::string& prefix, std::size_t base,
                     Layout& out) {
  std::size_t offset = base;
  for (const UlogField& f : log_.formats.at(name).fields) {
    const Primitive* p = primitive(f.type);
    const std::size_t one = p ? static_cast<std::size_t>(p->size) : sizes_.at(f.type);
    const int n = std::max(f.array, 1);
    if (is_padding(f.name)) {
      offset += one * static_cast<std::size_t>(n);
      continue;
    }
    const std::string full = prefix + f.name;
    if (p && p->kind == Kind::Char) {
      out.text_leaves.push_back(
          {static_cast<std::uint32_t>(offset), static_cast<std::uint32_t>(n)});
      out.text_columns.push_back(full);
      offset += static_cast<std::size_t>(n);
      continue;
    }
    for (int k = 0; k < n; ++k) {
      const std::string element =
          f.array > 0 ? std::string(full).append("[").append(std::to_string(k)).append("]") : full;
      if (p) {
        out.leaves.push_back({static_cast<std::uint32_t>(offset), p->kind});
        out.columns.push_back(element);
      } else {
        flatten(f.type, element + ".", offset, out);
      }
      offset += one;
    }
  }
}

int Parser::layout_of(std::size_t at, const std::string& name) {
  const auto it = layout_index_.find(name);
  if (it != layout_index_.end()) return it->second;
  std::set<std::string> visiting;
  Layout l;
  l.size = size_of(at, name, 0, visiting);
  flatten(name, "", 0, l);
  // the trailing padding a logger may leave out; the top-level uint64_t timestamp
  std::size_t offset = 0, end = 0;
  for (const UlogField& f : log_.formats.at(name).fields) {
    const Primitive* p = primitive(f.type);
    const std::size_t one = p ? static_cast<std::size_t>(p->size) : sizes_.at(f.type);
    if (f.name == "timestamp" && f.type == "uint64_t" && f.array == 0)
      l.timestamp = static_cast<int>(offset);
    offset += one * static_cast<std::size_t>(std::max(f.array, 1));
    if (!is_padding(f.name)) end = offset;
  }
  l.min_size = end;
  layouts_.push_back(std::move(l));
  layout_index_[name] = static_cast<int>(layouts_.size() - 1);
  return static_cast<int>(layouts_.size() - 1);
}

void Parser::check_all_formats(std::size_t at) {
  for (const auto& [name, f] : log_.formats) {
    std::set<std::string> visiting;
    size_of(at, name, 0, visiting);
  }
}

void Parser::info(std::size_t at, const std::uint8_t* p, std::size_t n, bool multi) {
  const std::size_t head = multi ? 2 : 1;
  need(at, multi ? 'M' : 'I', n, head);
  const std::size_t klen = p[head - 1];
  if (head + klen > n)
    fail(at, "an information key of " + std::to_string(klen) + " bytes in a message of " +
                 std::to_string(n));
  const auto [type, name] = key(at, std::string(reinterpret_cast<const char*>(p + head), klen));
  const std::uint8_t* v = p + head + klen;
  const std::size_t vn = n - head - klen;
  const auto [base, count] = split_array(type);
  const Primitive* prim = count >= 0 ? primitive(base) : nullptr;
  std::string value;
  if (!prim) {  // counted, said once at the end
    if (odd_info_++ == 0) odd_info_at_ = at;
    return;
  }
  const std::size_t want =
      static_cast<std::size_t>(prim->size) * static_cast<std::size_t>(std::max(count, 1));
  if (want != vn)
    fail(at, "information '" + name + "' of type " + type + " has " + std::to_string(vn) +
                 " bytes (" + std::to_string(want) + " expected)");
  if (prim->kind == Kind::Char) {
    value = text_of(v, vn);
  } else {
    std::ostringstream o;
    o.precision(17);
    for (int k = 0; k < std::max(count, 1); ++k) {
      if (k) o << ',';
      o << number(prim->kind, v + static_cast<std::size_t>(k * prim->size));
    }
    value = o.str();
  }
  if (!multi) {
    log_.info[name] = value;
    return;
  }
  std::vector<std::string>& parts = log_.info_multiple[name];
  if (p[0] != 0 && !parts.empty())
    parts.back() += value;
  else
    parts.push_back(value);
}

void Parser::parameter(std::size_t at, const std::uint8_t* p, std::size_t n, bool defaults) {
  const std::size_t head = defaults ? 2 : 1;
  need(at, defaults ? 'Q' : 'P', n, head);
  const std::size_t klen = p[head - 1];
  if (head + klen > n)
    fail(at, "a parameter key of " + std::to_string(klen) + " bytes in a message of " +
                 std::to_string(n));
  const auto [type, name] = key(at, std::string(reinterpret_cast<const char*>(p + head), klen));
  const std::size_t vn = n - head - klen;
  if ((type != "int32_t" && type != "float") || vn != 4)
    fail(at, "parameter '" + name + "' of type '" + type + "' with " + std::to_string(vn) +
                 " bytes (int32_t or float, 4 bytes)");
  const std::uint8_t* v = p + head + klen;
  const double value = type == "float" ? static_cast<double>(get<float>(v))
                                       : static_cast<double>(get<std::int32_t>(v));
  if (defaults) {
    log_.default_parameters[name] = value;
  } else {
    log_.parameters[name] = value;
    if (in_data_) ++log_.parameter_changes;
  }
}

void Parser::subscribe(std::size_t at, const std::uint8_t* p, std::size_t n) {
  need(at, 'A', n, 4);
  if (!in_data_) check_all_formats(at);
  in_data_ = true;
  UlogSubscription s;
  s.multi_id = p[0];
  s.msg_id = get<std::uint16_t>(p + 1);
  s.name = std::string(reinterpret_cast<const char*>(p + 3), n - 3);
  s.offset = at;
  Active& a = active_[static_cast<std::size_t>(s.msg_id)];
  if (a.layout >= 0 && !a.removed)
    fail(at, "msg_id " + std::to_string(s.msg_id) + " subscribed twice");
  if (!log_.formats.count(s.name))
    fail(at, "a subscription of '" + s.name + "', a format never defined");
  a = Active{};
  a.layout = layout_of(at, s.name);
  if (const UlogWanted* w = wanted(s.name, s.multi_id)) {
    // the leaves kept: those asked for (all where none are named)
    const Layout& l = layouts_[static_cast<std::size_t>(a.layout)];
    const auto asked = [&](const std::string& c) {
      return w->columns.empty() ||
             std::find(w->columns.begin(), w->columns.end(), c) != w->columns.end();
    };
    std::vector<std::string> columns, text_columns;
    for (std::size_t i = 0; i < l.columns.size(); ++i)
      if (asked(l.columns[i])) {
        a.leaves.push_back(static_cast<std::uint32_t>(i));
        columns.push_back(l.columns[i]);
      }
    for (std::size_t i = 0; i < l.text_columns.size(); ++i)
      if (asked(l.text_columns[i])) {
        a.text_leaves.push_back(static_cast<std::uint32_t>(i));
        text_columns.push_back(l.text_columns[i]);
      }
    // a re-subscription of the same topic and instance goes on in the same series
    for (std::size_t k = 0; k < log_.topics.size(); ++k)
      if (log_.topics[k].name == s.name && log_.topics[k].multi_id == s.multi_id) {
        if (log_.topics[k].columns != columns || log_.topics[k].text_columns != text_columns)
          fail(at, "'" + s.name + "' subscribed again with another format");
        a.topic = static_cast<int>(k);
      }
    if (a.topic < 0) {
      UlogTopic t;
      t.name = s.name;
      t.multi_id = s.multi_id;
      t.columns = std::move(columns);
      t.text_columns = std::move(text_columns);
      t.text.resize(t.text_columns.size());
      log_.topics.push_back(std::move(t));
      a.topic = static_cast<int>(log_.topics.size() - 1);
    }
  }
  log_.subscriptions.push_back(std::move(s));
}

void Parser::data(std::size_t at, const std::uint8_t* p, std::size_t n) {
  need(at, 'D', n, 2);
  const std::uint16_t id = get<std::uint16_t>(p);
  const Active& a = active_[id];
  if (a.layout < 0) fail(at, "data of msg_id " + std::to_string(id) + ", never subscribed");
  if (a.removed) fail(at, "data of msg_id " + std::to_string(id) + ", removed before");
  const Layout& l = layouts_[static_cast<std::size_t>(a.layout)];
  const std::size_t dn = n - 2;
  if (dn > l.size || dn < l.min_size)
    fail(at, "data of msg_id " + std::to_string(id) + " with " + std::to_string(dn) +
                 " bytes, but its format is " + std::to_string(l.size));
  const std::uint8_t* d = p + 2;
  ++log_.data_count;
  if (l.timestamp >= 0 && static_cast<std::size_t>(l.timestamp) + 8 <= dn)
    last_t_ = static_cast<double>(get<std::uint64_t>(d + l.timestamp)) * 1e-6;
  if (a.topic < 0) return;
  UlogTopic& t = log_.topics[static_cast<std::size_t>(a.topic)];
  for (const std::uint32_t i : a.leaves) {
    const Leaf& leaf = l.leaves[i];
    t.values.push_back(number(leaf.kind, d + leaf.offset));
  }
  for (std::size_t k = 0; k < a.text_leaves.size(); ++k) {
    const TextLeaf& leaf = l.text_leaves[a.text_leaves[k]];
    t.text[k].push_back(text_of(d + leaf.offset, leaf.length));
  }
}

void Parser::message(char type, std::size_t at, const std::uint8_t* p, std::size_t n) {
  switch (type) {
    case 'B':
      flag_bits(at, p, n);
      break;
    case 'F':
      format(at, p, n);
      break;
    case 'I':
      info(at, p, n, false);
      break;
    case 'M':
      info(at, p, n, true);
      break;
    case 'P':
      parameter(at, p, n, false);
      break;
    case 'Q':
      parameter(at, p, n, true);
      break;
    case 'A':
      subscribe(at, p, n);
      break;
    case 'D':
      data(at, p, n);
      break;
    case 'R': {
      need(at, 'R', n, 2);
      const std::uint16_t id = get<std::uint16_t>(p);
      Active& a = active_[id];
      if (a.layout < 0 || a.removed)
        fail(at, "the removal of msg_id " + std::to_string(id) + ", not subscribed");
      a.removed = true;
      break;
    }
    case 'L':
    case 'C': {
      const std::size_t head = type == 'C' ? 11 : 9;
      need(at, type, n, head);
      ++log_.string_count;
      if (log_.strings.size() < kKeep) {
        UlogString s;
        s.level = p[0] >= '0' && p[0] <= '7' ? p[0] - '0' : p[0];
        if (type == 'C') s.tag = get<std::uint16_t>(p + 1);
        s.t = static_cast<double>(get<std::uint64_t>(p + head - 8)) * 1e-6;
        s.text = std::string(reinterpret_cast<const char*>(p + head), n - head);
        log_.strings.push_back(std::move(s));
      }
      break;
    }
    case 'S':
      need(at, 'S', n, 8);
      ++log_.sync_count;
      if (std::memcmp(p, kSync, 8) != 0) ++bad_sync_;
      break;
    case 'O': {
      need(at, 'O', n, 2);
      const double d = get<std::uint16_t>(p) * 1e-3;
      ++log_.dropout_count;
      log_.dropout_total += d;
      if (log_.dropouts.size() < kKeep) log_.dropouts.push_back({at, last_t_, d});
      break;
    }
    default: {
      auto& u = unknown_[static_cast<std::uint8_t>(type)];
      if (u.first++ == 0) u.second = at;
      break;
    }
  }
}

UlogLog Parser::run() {
  const std::size_t size = b_.size();
  if (size < kHeader || std::memcmp(b_.data(), kMagic, 7) != 0)
    fail(0, size < kHeader ? "shorter than a ULog header (16 bytes)"
                           : "not a ULog file (no 'ULog' magic)");
  log_.version = b_[7];
  if (log_.version > 1) fail(7, "ULog version " + std::to_string(log_.version) + " (reads 0, 1)");
  log_.start_us = get<std::uint64_t>(b_.data() + 8);
  std::size_t pos = kHeader;
  std::size_t segment = 0;  // the appended data sections passed
  while (true) {
    const std::size_t end =
        segment < log_.appended_offsets.size() ? log_.appended_offsets[segment] : size;
    std::size_t need_bytes = 3;
    if (pos + 3 <= end) need_bytes = 3 + get<std::uint16_t>(b_.data() + pos);
    if (pos + need_bytes > end) {
      if (pos < end) {
        const std::string what = pos + 3 <= end
                                     ? "the last message (type '" +
                                           std::string(1, static_cast<char>(b_[pos + 2])) + "', " +
                                           std::to_string(need_bytes) + " bytes)"
                                     : "a last message header";
        note(pos, what + " cut off by " +
                      (end == size ? std::string("the end of the file")
                                   : "the appended data at byte " + std::to_string(end)) +
                      ": left out");
      }
      if (segment < log_.appended_offsets.size()) {
        pos = log_.appended_offsets[segment++];
        continue;
      }
      break;
    }
    const char type = static_cast<char>(b_[pos + 2]);
    message(type, pos, b_.data() + pos + 3, need_bytes - 3);
    ++log_.message_count;
    pos += need_bytes;
  }
  for (const auto& [type, u] : unknown_)
    note(u.second, std::to_string(u.first) + " message(s) of the unknown type " +
                       std::to_string(type) + " skipped");
  if (odd_info_)
    note(odd_info_at_,
         std::to_string(odd_info_) + " information message(s) of a type it does not know skipped");
  if (bad_sync_)
    log_.notes.push_back(std::to_string(bad_sync_) + " sync message(s) without the sync magic");
  if (log_.dropout_count)
    log_.notes.push_back(std::to_string(log_.dropout_count) + " dropout(s), " +
                         std::to_string(log_.dropout_total) + " s lost in all");
  if (log_.parameter_changes)
    log_.notes.push_back(std::to_string(log_.parameter_changes) +
                         " parameter change(s) in flight (the last value kept)");
  return std::move(log_);
}

}  // namespace

int UlogTopic::column(const std::string& column_name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == column_name) return static_cast<int>(i);
  return -1;
}

const UlogTopic* UlogLog::topic(const std::string& topic_name, int multi_id) const {
  for (const UlogTopic& t : topics)
    if (t.name == topic_name && t.multi_id == multi_id) return &t;
  return nullptr;
}

int ulog_type_size(const std::string& type) {
  const Primitive* p = primitive(type);
  return p ? p->size : 0;
}

bool is_ulog(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= 7 && std::memcmp(bytes.data(), kMagic, 7) == 0;
}

UlogLog parse_ulog(std::span<const std::uint8_t> bytes, const std::string& name,
                   const std::vector<UlogWanted>& wanted) {
  return Parser(bytes, name, wanted).run();
}

}  // namespace slung::io

#include "tools/pliant/topic/sample_json.hpp"

#include <fastrtps/types/DynamicType.h>
#include <fastrtps/types/DynamicTypeMember.h>
#include <fastrtps/types/MemberDescriptor.h>
#include <fastrtps/types/TypeDescriptor.h>
#include <fastrtps/types/TypeObjectFactory.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include <fmt/format.h>

#include "pliant/idl/registry.hpp"

namespace pliant::topic {

namespace types = eprosima::fastrtps::types;
using json = nlohmann::ordered_json;
using types::DynamicType_ptr;
using types::MemberId;
using types::TypeKind;

types::DynamicType_ptr dynamic_type_for(const std::string& type_name, std::string* why) {
  pliant::idl::link_pliant_idl();
  auto& registry = pliant::idl::TypeRegistry::instance();
  if (!registry.contains(type_name)) {
    if (why) {
      *why = fmt::format("type '{}' is not one of the {} IDL types linked into this tool", type_name,
                         registry.names().size());
    }
    return {};
  }
  registry.register_all_type_objects();
  auto* factory = types::TypeObjectFactory::get_instance();
  // Only the complete TypeObject carries member names; the minimal one has name hashes.
  const types::TypeIdentifier* id = factory->get_type_identifier(type_name, /*complete=*/true);
  const types::TypeObject* object = id ? factory->get_type_object(id) : nullptr;
  if (!id || !object) {
    if (why) {
      *why = fmt::format("no complete XTypes TypeObject is registered for '{}' (IDL not compiled with "
                         "fastddsgen -typeobject?)",
                         type_name);
    }
    return {};
  }
  DynamicType_ptr type = factory->build_dynamic_type(type_name, id, object);
  if (!type && why) *why = fmt::format("Fast DDS cannot build a DynamicType from the TypeObject of '{}'", type_name);
  return type;
}

namespace {

const char* kind_name(TypeKind kind) {
  switch (kind) {
    case types::TK_BOOLEAN: return "boolean";
    case types::TK_BYTE: return "octet";
    case types::TK_INT16: return "int16";
    case types::TK_INT32: return "int32";
    case types::TK_INT64: return "int64";
    case types::TK_UINT16: return "uint16";
    case types::TK_UINT32: return "uint32";
    case types::TK_UINT64: return "uint64";
    case types::TK_FLOAT32: return "float";
    case types::TK_FLOAT64: return "double";
    case types::TK_FLOAT128: return "long double";
    case types::TK_CHAR8: return "char";
    case types::TK_CHAR16: return "wchar";
    case types::TK_STRING8: return "string";
    case types::TK_STRING16: return "wstring";
    case types::TK_ALIAS: return "alias";
    case types::TK_ENUM: return "enum";
    case types::TK_BITMASK: return "bitmask";
    case types::TK_ANNOTATION: return "annotation";
    case types::TK_STRUCTURE: return "struct";
    case types::TK_UNION: return "union";
    case types::TK_BITSET: return "bitset";
    case types::TK_SEQUENCE: return "sequence";
    case types::TK_ARRAY: return "array";
    case types::TK_MAP: return "map";
    default: return "unknown";
  }
}

void append_utf8(std::string& out, std::uint32_t cp) {
  if (cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) cp = 0xFFFD;
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}



json floating(long double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return static_cast<double>(v);
}

bool is_primitive(TypeKind kind) {
  switch (kind) {
    case types::TK_BOOLEAN:
    case types::TK_BYTE:
    case types::TK_INT16:
    case types::TK_INT32:
    case types::TK_INT64:
    case types::TK_UINT16:
    case types::TK_UINT32:
    case types::TK_UINT64:
    case types::TK_FLOAT32:
    case types::TK_FLOAT64:
    case types::TK_FLOAT128:
    case types::TK_CHAR8:
    case types::TK_CHAR16:
      return true;
    default:
      return false;
  }
}

// CDR size of a primitive (fast-cdr 1.0: wchar travels as 4 bytes, long double as 16).
std::size_t primitive_size(TypeKind kind) {
  switch (kind) {
    case types::TK_BOOLEAN:
    case types::TK_BYTE:
    case types::TK_CHAR8:
      return 1;
    case types::TK_INT16:
    case types::TK_UINT16:
      return 2;
    case types::TK_INT32:
    case types::TK_UINT32:
    case types::TK_FLOAT32:
    case types::TK_CHAR16:
    case types::TK_ENUM:
      return 4;
    case types::TK_INT64:
    case types::TK_UINT64:
    case types::TK_FLOAT64:
      return 8;
    case types::TK_FLOAT128:
      return 16;
    default:
      return 0;
  }
}

// Where the decoder is, for error messages only: built on the stack, formatted on failure.
struct Path {
  const Path* parent;
  const char* member;  // null: an index
  std::size_t index;
  std::string text() const {
    std::string head = parent ? parent->text() : std::string();
    if (member) return head.empty() ? std::string(member) : head + "." + member;
    return (head.empty() ? std::string("<sample>") : head) + "[" + std::to_string(index) + "]";
  }
};

std::string where(const Path* p) { return p ? p->text() : std::string("<sample>"); }

}  // namespace

struct SampleCodec::Node {
  TypeKind kind = types::TK_NONE;
  std::string type_name;
  struct Member {
    std::string name;
    const Node* type = nullptr;
  };
  std::vector<Member> members;          // struct
  const Node* element = nullptr;        // sequence, array, map (value)
  const Node* key = nullptr;            // map
  std::vector<std::uint32_t> dims;      // array
  std::map<std::uint32_t, std::string> enumerators;
  std::uint32_t bound = 0;              // string, wstring, sequence: most elements; 0 = unbounded
  std::size_t min_size = 0;             // fewest CDR bytes one value takes (bounds counts)
};

namespace {

using Node = SampleCodec::Node;

std::vector<types::DynamicTypeMember*> members_in_order(const DynamicType_ptr& type) {
  std::map<MemberId, types::DynamicTypeMember*> by_id;
  type->get_all_members(by_id);
  std::vector<types::DynamicTypeMember*> members;
  members.reserve(by_id.size());
  for (const auto& kv : by_id) members.push_back(kv.second);
  std::sort(members.begin(), members.end(), [](const types::DynamicTypeMember* a, const types::DynamicTypeMember* b) {
    return a->get_descriptor()->get_index() < b->get_descriptor()->get_index();
  });
  return members;
}

bool host_little_endian() {
  const std::uint16_t one = 1;
  std::uint8_t first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

class Cursor {
 public:
  Cursor(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {
    if (size < 4) throw DecodeError(fmt::format("payload of {} bytes has no encapsulation header", size));
    // Only plain CDR (what Fast DDS 2.9 sends for @final types); XCDR2 and parameter lists
    // are not decoded.
    if (data[0] != 0 || data[1] > 1) {
      throw DecodeError(fmt::format("encapsulation 0x{:02x}{:02x} is not plain CDR", data[0], data[1]));
    }
    little_ = data[1] == 1;
    pos_ = 4;
  }

  std::size_t remaining() const { return size_ - pos_; }

  const std::uint8_t* take(std::size_t n, const Path* path) {
    if (n > size_ - pos_) {
      throw DecodeError(fmt::format("{}: payload truncated (needs {} bytes at offset {}, has {})", where(path), n, pos_,
                                    size_));
    }
    const std::uint8_t* p = data_ + pos_;
    pos_ += n;
    return p;
  }

  // CDR aligns each primitive to its size (at most 8), counted from the end of the header.
  void align(std::size_t n, const Path* path) {
    const std::size_t off = (pos_ - 4) % n;
    if (off) take(n - off, path);
  }

  template <class T>
  T read(const Path* path) {
    align(std::min<std::size_t>(sizeof(T), 8), path);
    std::uint8_t bytes[sizeof(T)];
    std::memcpy(bytes, take(sizeof(T), path), sizeof(T));
    if (little_ != host_little_endian()) std::reverse(bytes, bytes + sizeof(T));
    T v;
    std::memcpy(&v, bytes, sizeof(T));
    return v;
  }

  std::uint32_t read_count(std::size_t min_element_size, const Path* path) {
    const auto n = read<std::uint32_t>(path);
    if (min_element_size > 0 && n > remaining() / min_element_size) {
      throw DecodeError(fmt::format("{}: count {} does not fit in the {} bytes left", where(path), n, remaining()));
    }
    return n;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  bool little_ = true;
};

json read_primitive(Cursor& in, TypeKind kind, const Path* path) {
  switch (kind) {
    case types::TK_BOOLEAN: {
      const auto v = in.read<std::uint8_t>(path);
      if (v > 1) throw DecodeError(fmt::format("{}: boolean byte is {}", where(path), v));
      return v == 1;
    }
    case types::TK_BYTE: return in.read<std::uint8_t>(path);
    case types::TK_INT16: return in.read<std::int16_t>(path);
    case types::TK_UINT16: return in.read<std::uint16_t>(path);
    case types::TK_INT32: return in.read<std::int32_t>(path);
    case types::TK_UINT32: return in.read<std::uint32_t>(path);
    case types::TK_INT64: return in.read<std::int64_t>(path);
    case types::TK_UINT64: return in.read<std::uint64_t>(path);
    case types::TK_FLOAT32: return floating(in.read<float>(path));
    case types::TK_FLOAT64: return floating(in.read<double>(path));
    case types::TK_FLOAT128: {
      static_assert(sizeof(long double) == 16, "long double travels as 16 bytes");
      return floating(in.read<long double>(path));
    }
    case types::TK_CHAR8: return std::string(1, static_cast<char>(in.read<std::uint8_t>(path)));
    case types::TK_CHAR16: {
      std::string out;
      append_utf8(out, in.read<std::uint32_t>(path));
      return out;
    }
    default:
      throw DecodeError(fmt::format("{}: {} is not a primitive", where(path), kind_name(kind)));
  }
}

json decode_node(Cursor& in, const Node& n, const Path* path);

json decode_array_dims(Cursor& in, const Node& n, std::size_t dim, std::size_t& flat, const Path* path) {
  json out = json::array();
  out.get_ref<json::array_t&>().reserve(n.dims[dim]);
  for (std::uint32_t i = 0; i < n.dims[dim]; ++i) {
    if (dim + 1 < n.dims.size()) {
      out.push_back(decode_array_dims(in, n, dim + 1, flat, path));
    } else {
      const Path item{path, nullptr, flat++};
      out.push_back(decode_node(in, *n.element, &item));
    }
  }
  return out;
}

json decode_node(Cursor& in, const Node& n, const Path* path) {
  if (is_primitive(n.kind)) return read_primitive(in, n.kind, path);
  switch (n.kind) {
    case types::TK_STRING8: {
      const std::uint32_t len = in.read_count(1, path);
      const auto* p = reinterpret_cast<const char*>(in.take(len, path));
      // The length counts the terminating NUL, which is not part of the value.
      return std::string(p, len > 0 && p[len - 1] == '\0' ? len - 1 : len);
    }
    case types::TK_STRING16: {
      const std::uint32_t len = in.read_count(4, path);
      std::string out;
      for (std::uint32_t i = 0; i < len; ++i) append_utf8(out, in.read<std::uint32_t>(path));
      return out;
    }
    case types::TK_ENUM: {
      const auto v = in.read<std::uint32_t>(path);
      auto it = n.enumerators.find(v);
      if (it == n.enumerators.end()) {
        throw DecodeError(fmt::format("{}: {} is not an enumerator of {}", where(path), v, n.type_name));
      }
      return it->second;
    }
    case types::TK_STRUCTURE: {
      json out = json::object();
      for (const auto& m : n.members) {
        const Path item{path, m.name.c_str(), 0};
        out[m.name] = decode_node(in, *m.type, &item);
      }
      return out;
    }
    case types::TK_SEQUENCE: {
      const std::uint32_t count = in.read_count(n.element->min_size, path);
      json out = json::array();
      auto& items = out.get_ref<json::array_t&>();
      items.reserve(count);
      for (std::uint32_t i = 0; i < count; ++i) {
        const Path item{path, nullptr, i};
        items.push_back(decode_node(in, *n.element, &item));
      }
      return out;
    }
    case types::TK_ARRAY: {
      std::size_t flat = 0;
      return decode_array_dims(in, n, 0, flat, path);
    }
    case types::TK_MAP: {
      const std::uint32_t count = in.read_count(n.key->min_size + n.element->min_size, path);
      const bool by_name = n.key->kind == types::TK_STRING8;
      json out = by_name ? json::object() : json::array();
      for (std::uint32_t i = 0; i < count; ++i) {
        const Path item{path, nullptr, i};
        json k = decode_node(in, *n.key, &item);
        json v = decode_node(in, *n.element, &item);
        if (by_name) {
          out[k.get<std::string>()] = std::move(v);
        } else {
          out.push_back({{"key", std::move(k)}, {"value", std::move(v)}});
        }
      }
      return out;
    }
    default:
      throw DecodeError(fmt::format("{}: cannot decode kind {}", where(path), kind_name(n.kind)));
  }
}

bool plain_key(const std::string& key) {
  if (key.empty() || !(std::isalpha(static_cast<unsigned char>(key[0])) || key[0] == '_')) return false;
  return std::all_of(key.begin(), key.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

bool inline_in_yaml(const json& v) {
  if (v.is_object()) return v.empty();
  if (v.is_array()) return std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_primitive(); });
  return true;
}

std::string scalar_text(const json& v) { return v.dump(-1, ' ', false, json::error_handler_t::replace); }

// Flow style with ", " separators: a sequence of numbers stays on one readable line.
std::string yaml_inline(const json& v) {
  if (!v.is_array() || v.empty()) return scalar_text(v);
  std::string out = "[";
  for (const json& e : v) out += (out.size() > 1 ? ", " : "") + scalar_text(e);
  return out + "]";
}

void emit_yaml(const json& v, int indent, std::string& out);

void emit_yaml_object_items(const json& v, int indent, bool first_line_prefixed, std::string& out) {
  bool first = true;
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (!(first && first_line_prefixed)) out.append(static_cast<std::size_t>(indent), ' ');
    first = false;
    out += plain_key(it.key()) ? it.key() : scalar_text(json(it.key()));
    out += ":";
    if (inline_in_yaml(it.value())) {
      out += " " + yaml_inline(it.value()) + "\n";
    } else {
      out += "\n";
      emit_yaml(it.value(), indent + 2, out);
    }
  }
}

void emit_yaml(const json& v, int indent, std::string& out) {
  if (v.is_object() && !v.empty()) {
    emit_yaml_object_items(v, indent, false, out);
  } else if (v.is_array() && !inline_in_yaml(v)) {
    for (const json& e : v) {
      out.append(static_cast<std::size_t>(indent), ' ');
      out += "-";
      if (e.is_object() && !e.empty()) {
        out += " ";
        emit_yaml_object_items(e, indent + 2, true, out);
      } else if (inline_in_yaml(e)) {
        out += " " + yaml_inline(e) + "\n";
      } else {
        out += "\n";
        emit_yaml(e, indent + 2, out);
      }
    }
  } else {
    out.append(static_cast<std::size_t>(indent), ' ');
    out += yaml_inline(v) + "\n";
  }
}


// The bound a string or sequence type was declared with, 0 when unbounded. Fast DDS 2.9
// builds an unbounded string/sequence from its TypeObject with the builder's default bound
// (255 characters, 100 elements), so a declared bound of exactly that size cannot be told
// apart from none and is not enforced.
std::uint32_t declared_bound(const DynamicType_ptr& type, std::uint32_t builder_default) {
  if (type->get_bounds_size() == 0) return 0;
  const std::uint32_t b = type->get_bounds(0);
  return b == types::BOUND_UNLIMITED || b == builder_default ? 0 : b;
}

// ---------------------------------------------------------------------------------- encoding

// Plain CDR in host byte order, the mirror of Cursor.
class Writer {
 public:
  Writer() : out_{0x00, static_cast<std::uint8_t>(host_little_endian() ? 0x01 : 0x00), 0x00, 0x00} {}
  void align(std::size_t n) {
    const std::size_t off = (out_.size() - 4) % n;
    if (off) out_.insert(out_.end(), n - off, 0);
  }
  template <class T>
  void put(T v) {
    align(std::min<std::size_t>(sizeof(T), 8));
    std::uint8_t bytes[sizeof(T)] = {};
    // An x87 long double has 10 value bytes in its 16: the rest is left zero, not stack noise.
    constexpr std::size_t value_bytes =
        std::is_same_v<T, long double> && std::numeric_limits<long double>::digits == 64 ? 10 : sizeof(T);
    std::memcpy(bytes, &v, value_bytes);
    out_.insert(out_.end(), bytes, bytes + sizeof(T));
  }
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    out_.insert(out_.end(), b, b + n);
  }
  std::vector<std::uint8_t> take() { return std::move(out_); }

 private:
  std::vector<std::uint8_t> out_;
};

// The value as the user wrote it, shortened for a message.
std::string shown(const json& v) {
  std::string text = v.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

[[noreturn]] void wrong(const Path* path, const std::string& expected, const json& got) {
  throw EncodeError(fmt::format("{}: expected {}, got {} {}", where(path), expected, got.type_name(), shown(got)));
}

template <class T>
T integer(const json& v, const Path* path, TypeKind kind) {
  using Limits = std::numeric_limits<T>;
  const auto out_of_range = [&] {
    throw EncodeError(fmt::format("{}: {} is outside the range of {} ({}..{})", where(path), shown(v), kind_name(kind),
                                  +Limits::min(), +Limits::max()));
  };
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(Limits::max())) out_of_range();
    return static_cast<T>(u);
  }
  if (v.is_number_integer()) {
    const auto i = v.get<std::int64_t>();
    if ((Limits::is_signed && i < static_cast<std::int64_t>(Limits::min())) || (!Limits::is_signed && i < 0) ||
        (i > 0 && static_cast<std::uint64_t>(i) > static_cast<std::uint64_t>(Limits::max()))) {
      out_of_range();
    }
    return static_cast<T>(i);
  }
  if (v.is_number_float()) {
    // Long double holds every 64-bit integer exactly (x86: 64-bit mantissa).
    const long double d = v.get<double>();
    if (!std::isfinite(d) || std::trunc(d) != d) {
      throw EncodeError(fmt::format("{}: {} is not a whole number ({})", where(path), shown(v), kind_name(kind)));
    }
    if (d < static_cast<long double>(Limits::min()) || d > static_cast<long double>(Limits::max())) out_of_range();
    return static_cast<T>(d);
  }
  wrong(path, fmt::format("a whole number ({})", kind_name(kind)), v);
}

long double floating_value(const json& v, const Path* path, TypeKind kind) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {
    const auto& s = v.get_ref<const std::string&>();
    if (s == "nan") return std::numeric_limits<long double>::quiet_NaN();
    if (s == "inf") return std::numeric_limits<long double>::infinity();
    if (s == "-inf") return -std::numeric_limits<long double>::infinity();
  }
  wrong(path, fmt::format("a number or \"nan\", \"inf\", \"-inf\" ({})", kind_name(kind)), v);
}

// UTF-8 -> code points; throws naming the member on malformed input.
std::vector<std::uint32_t> code_points(const std::string& s, const Path* path) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t len = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (len == 0 || i + len > s.size()) {
      throw EncodeError(fmt::format("{}: invalid UTF-8 at byte {}", where(path), i));
    }
    std::uint32_t cp = len == 1 ? c : c & (0x7F >> len);
    for (std::size_t k = 1; k < len; ++k) {
      const auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc >> 6) != 0x2) throw EncodeError(fmt::format("{}: invalid UTF-8 at byte {}", where(path), i + k));
      cp = (cp << 6) | (cc & 0x3F);
    }
    out.push_back(cp);
    i += len;
  }
  return out;
}

const std::string& string_value(const json& v, const Path* path, TypeKind kind) {
  if (!v.is_string()) wrong(path, fmt::format("a string ({})", kind_name(kind)), v);
  return v.get_ref<const std::string&>();
}

void encode_primitive(Writer& w, TypeKind kind, const json& v, const Path* path) {
  switch (kind) {
    case types::TK_BOOLEAN:
      if (!v.is_boolean()) wrong(path, "true or false (boolean)", v);
      w.put<std::uint8_t>(v.get<bool>() ? 1 : 0);
      return;
    case types::TK_BYTE: w.put(integer<std::uint8_t>(v, path, kind)); return;
    case types::TK_INT16: w.put(integer<std::int16_t>(v, path, kind)); return;
    case types::TK_UINT16: w.put(integer<std::uint16_t>(v, path, kind)); return;
    case types::TK_INT32: w.put(integer<std::int32_t>(v, path, kind)); return;
    case types::TK_UINT32: w.put(integer<std::uint32_t>(v, path, kind)); return;
    case types::TK_INT64: w.put(integer<std::int64_t>(v, path, kind)); return;
    case types::TK_UINT64: w.put(integer<std::uint64_t>(v, path, kind)); return;
    case types::TK_FLOAT32: {
      const long double d = floating_value(v, path, kind);
      if (std::isfinite(d) && std::fabs(d) > std::numeric_limits<float>::max()) {
        throw EncodeError(fmt::format("{}: {} is outside the range of float", where(path), shown(v)));
      }
      w.put(static_cast<float>(d));
      return;
    }
    case types::TK_FLOAT64: w.put(static_cast<double>(floating_value(v, path, kind))); return;
    case types::TK_FLOAT128: w.put(floating_value(v, path, kind)); return;
    case types::TK_CHAR8: {
      const std::string& s = string_value(v, path, kind);
      if (s.size() != 1) {
        throw EncodeError(fmt::format("{}: a char is one byte, got the {}-byte string {}", where(path), s.size(), shown(v)));
      }
      w.put(static_cast<std::uint8_t>(s[0]));
      return;
    }
    case types::TK_CHAR16: {
      const auto cps = code_points(string_value(v, path, kind), path);
      if (cps.size() != 1) {
        throw EncodeError(fmt::format("{}: a wchar is one character, got {} in {}", where(path), cps.size(), shown(v)));
      }
      w.put(cps[0]);
      return;
    }
    default:
      throw EncodeError(fmt::format("{}: {} is not a primitive", where(path), kind_name(kind)));
  }
}

void check_bound(const Node& n, std::size_t count, const char* what, const Path* path) {
  if (n.bound != 0 && count > n.bound) {
    throw EncodeError(fmt::format("{}: {} {} exceed the bound {} of {}", where(path), count, what, n.bound, n.type_name));
  }
}

// The value a default-constructed sample holds: what a missing member becomes.
json zero_value(const Node& n) {
  switch (n.kind) {
    case types::TK_BOOLEAN: return false;
    case types::TK_CHAR8:
    case types::TK_CHAR16: return std::string(1, '\0');
    case types::TK_STRING8:
    case types::TK_STRING16: return "";
    case types::TK_ENUM: return n.enumerators.empty() ? json(0) : json(n.enumerators.begin()->second);
    case types::TK_STRUCTURE: return json::object();  // every member missing: zero too
    case types::TK_SEQUENCE: return json::array();
    case types::TK_MAP: return n.key->kind == types::TK_STRING8 ? json::object() : json::array();
    case types::TK_ARRAY: {
      json v = zero_value(*n.element);
      for (auto d = n.dims.rbegin(); d != n.dims.rend(); ++d) v = json(json::array_t(*d, v));
      return v;
    }
    default: return 0;
  }
}

void encode_node(Writer& w, const Node& n, const json& v, const Path* path);

void encode_array_dims(Writer& w, const Node& n, std::size_t dim, const json& v, std::size_t& flat, const Path* path) {
  if (!v.is_array() || v.size() != n.dims[dim]) {
    const std::string expected = fmt::format("an array of {} element(s) (dimension {} of {})", n.dims[dim], dim + 1,
                                             n.type_name);
    if (!v.is_array()) wrong(path, expected, v);
    throw EncodeError(fmt::format("{}: expected {}, got {} element(s)", where(path), expected, v.size()));
  }
  for (const json& e : v) {
    if (dim + 1 < n.dims.size()) {
      encode_array_dims(w, n, dim + 1, e, flat, path);
    } else {
      const Path item{path, nullptr, flat++};
      encode_node(w, *n.element, e, &item);
    }
  }
}

void encode_node(Writer& w, const Node& n, const json& v, const Path* path) {
  if (is_primitive(n.kind)) return encode_primitive(w, n.kind, v, path);
  switch (n.kind) {
    case types::TK_STRING8: {
      const std::string& s = string_value(v, path, n.kind);
      if (s.find('\0') != std::string::npos) {
        throw EncodeError(fmt::format("{}: a string cannot hold a NUL character", where(path)));
      }
      check_bound(n, s.size(), "characters", path);
      // The length counts the terminating NUL.
      w.put(static_cast<std::uint32_t>(s.size() + 1));
      w.raw(s.c_str(), s.size() + 1);
      return;
    }
    case types::TK_STRING16: {
      const auto cps = code_points(string_value(v, path, n.kind), path);
      check_bound(n, cps.size(), "characters", path);
      w.put(static_cast<std::uint32_t>(cps.size()));
      for (std::uint32_t cp : cps) w.put(cp);
      return;
    }
    case types::TK_ENUM: {
      if (v.is_string()) {
        for (const auto& [value, name] : n.enumerators) {
          if (name == v.get_ref<const std::string&>()) return w.put(value);
        }
      } else if (v.is_number_integer() && v.get<std::int64_t>() >= 0 &&
                 n.enumerators.count(static_cast<std::uint32_t>(v.get<std::int64_t>()))) {
        return w.put(static_cast<std::uint32_t>(v.get<std::int64_t>()));
      }
      std::string names;
      for (const auto& kv : n.enumerators) names += (names.empty() ? "" : ", ") + kv.second;
      throw EncodeError(fmt::format("{}: {} is not an enumerator of {} (one of: {})", where(path), shown(v), n.type_name,
                                    names));
    }
    case types::TK_STRUCTURE: {
      if (!v.is_object()) wrong(path, fmt::format("an object ({})", n.type_name), v);
      for (auto it = v.begin(); it != v.end(); ++it) {
        const bool known = std::any_of(n.members.begin(), n.members.end(),
                                       [&](const Node::Member& m) { return m.name == it.key(); });
        if (!known) {
          std::string names;
          for (const auto& m : n.members) names += (names.empty() ? "" : ", ") + m.name;
          const Path item{path, it.key().c_str(), 0};
          throw EncodeError(fmt::format("{}: {} has no member '{}' (members: {})", where(&item), n.type_name, it.key(),
                                        names));
        }
      }
      for (const auto& m : n.members) {
        const Path item{path, m.name.c_str(), 0};
        auto it = v.find(m.name);
        encode_node(w, *m.type, it != v.end() ? *it : zero_value(*m.type), &item);
      }
      return;
    }
    case types::TK_SEQUENCE: {
      if (!v.is_array()) wrong(path, fmt::format("an array ({})", n.type_name), v);
      check_bound(n, v.size(), "elements", path);
      w.put(static_cast<std::uint32_t>(v.size()));
      std::size_t i = 0;
      for (const json& e : v) {
        const Path item{path, nullptr, i++};
        encode_node(w, *n.element, e, &item);
      }
      return;
    }
    case types::TK_ARRAY: {
      std::size_t flat = 0;
      return encode_array_dims(w, n, 0, v, flat, path);
    }
    case types::TK_MAP: {
      const bool by_name = n.key->kind == types::TK_STRING8;
      if (by_name ? !v.is_object() : !v.is_array()) {
        wrong(path, by_name ? "an object (map with string keys)" : "an array of {\"key\": k, \"value\": v}", v);
      }
      w.put(static_cast<std::uint32_t>(v.size()));
      std::size_t i = 0;
      for (auto it = v.begin(); it != v.end(); ++it, ++i) {
        const Path item{path, nullptr, i};
        if (by_name) {
          encode_node(w, *n.key, json(it.key()), &item);
          encode_node(w, *n.element, it.value(), &item);
        } else {
          const json& entry = it.value();
          if (!entry.is_object() || entry.size() != 2 || !entry.contains("key") || !entry.contains("value")) {
            wrong(&item, "an object {\"key\": k, \"value\": v}", entry);
          }
          encode_node(w, *n.key, entry["key"], &item);
          encode_node(w, *n.element, entry["value"], &item);
        }
      }
      return;
    }
    default:
      throw EncodeError(fmt::format("{}: cannot encode kind {}", where(path), kind_name(n.kind)));
  }
}

}  // namespace

SampleCodec::SampleCodec(const DynamicType_ptr& type) {
  if (!type) throw DecodeError("no type given");
  type_name_ = type->get_name();
  root_ = compile(type, type_name_);
}

SampleCodec::~SampleCodec() = default;

const std::string& SampleCodec::type_name() const { return type_name_; }

const SampleCodec::Node* SampleCodec::compile(const DynamicType_ptr& declared, const std::string& path) {
  // Fast DDS hands out fresh DynamicType objects for member types, so a recursive IDL type
  // would not hit the memo below: bound the nesting instead.
  if (path.size() > 4096) throw DecodeError(fmt::format("{}...: type nesting too deep", path.substr(0, 200)));
  DynamicType_ptr type = declared;
  // Typedefs only rename: decode the base type.
  for (int depth = 0; type && type->get_kind() == types::TK_ALIAS; ++depth) {
    if (depth > 64) throw DecodeError(fmt::format("{}: alias chain too deep", path));
    type = type->get_type_descriptor()->get_base_type();
  }
  if (!type) throw DecodeError(fmt::format("{}: the type information is incomplete", path));
  if (auto it = by_type_.find(type.get()); it != by_type_.end()) return it->second;

  Node& n = nodes_.emplace_back();
  by_type_[type.get()] = &n;  // before the members: recursive types refer back to it
  n.kind = type->get_kind();
  n.type_name = type->get_name();
  const types::TypeDescriptor* desc = type->get_type_descriptor();
  n.min_size = primitive_size(n.kind);
  switch (n.kind) {
    case types::TK_STRING8:
    case types::TK_STRING16:
      n.min_size = 4;
      n.bound = declared_bound(type, types::MAX_STRING_LENGTH);
      break;
    case types::TK_ENUM:
      for (types::DynamicTypeMember* m : members_in_order(type)) n.enumerators[m->get_id()] = m->get_name();
      break;
    case types::TK_STRUCTURE:
      if (desc->get_base_type()) {
        throw DecodeError(fmt::format("{}: struct inheritance ({}) is not supported", path, n.type_name));
      }
      for (types::DynamicTypeMember* m : members_in_order(type)) {
        Node::Member member;
        member.name = m->get_name();
        member.type = compile(m->get_descriptor()->get_type(), path + "." + member.name);
        n.members.push_back(member);
      }
      break;
    case types::TK_SEQUENCE:
      n.element = compile(desc->get_element_type(), path + "[]");
      n.min_size = 4;
      n.bound = declared_bound(type, static_cast<std::uint32_t>(types::MAX_ELEMENTS_COUNT));
      break;
    case types::TK_ARRAY: {
      n.element = compile(desc->get_element_type(), path + "[]");
      std::size_t total = 1;
      for (std::uint32_t k = 0; k < type->get_bounds_size(); ++k) {
        n.dims.push_back(type->get_bounds(k));
        total *= n.dims.back();
      }
      if (n.dims.empty()) throw DecodeError(fmt::format("{}: array without dimensions", path));
      n.min_size = total * n.element->min_size;
      break;
    }
    case types::TK_UNION:
      // fastddsgen 2.3 omits the default flag from union TypeObjects and Fast DDS 2.9 drops
      // some cases (the default one, a case labelled 0) when it builds the DynamicType: the
      // active member cannot always be known, and a wrong guess misreads everything after it.
      throw DecodeError(fmt::format("{}: unions ({}) cannot be decoded: Fast DDS 2.9 loses some of their cases "
                                    "in the type information",
                                    path, n.type_name));
    case types::TK_MAP:
      n.key = compile(desc->get_key_element_type(), path + ".key");
      n.element = compile(desc->get_element_type(), path + ".value");
      n.min_size = 4;
      break;
    default:
      if (!is_primitive(n.kind)) {
        throw DecodeError(fmt::format("{}: members of kind {} ({}) are not supported", path, kind_name(n.kind),
                                      n.type_name));
      }
  }
  // Struct sizes are known only once every member is compiled.
  if (n.kind == types::TK_STRUCTURE) {
    for (const auto& m : n.members) n.min_size += m.type->min_size;
  }
  return &n;
}

json SampleCodec::decode(const std::uint8_t* payload, std::size_t size) const {
  Cursor in(payload, size);
  return decode_node(in, *root_, nullptr);
}

std::vector<std::uint8_t> SampleCodec::encode(const json& value) const {
  Writer out;
  encode_node(out, *root_, value, nullptr);
  return out.take();
}

std::string to_json_line(const json& value) { return scalar_text(value); }

std::string to_yaml(const json& value) {
  std::string out;
  emit_yaml(value, 0, out);
  return out;
}

}  // namespace pliant::topic

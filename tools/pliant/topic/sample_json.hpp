#pragma once
// Decoding (`pliant topic echo`) and encoding (`pliant topic pub`) samples of any project
// IDL type without compile-time knowledge of it.
//
// The XTypes TypeObject that `fastddsgen -typeobject` generated gives a Fast DDS 2.9
// DynamicType; SampleCodec compiles that type into a plan once and then turns each
// serialized payload (plain CDR / XCDR1, as every @final project type is sent) straight into
// JSON, or JSON straight into a payload. Samples are deliberately not materialised as Fast
// DDS DynamicData: 2.9 frees a DynamicData element by element with a linear search in a
// global registry (DynamicDataFactory::delete_data), which made one 1M-double sample take
// 77 s to free. One plan for both directions keeps them inverse by construction.

#include <fastrtps/types/DynamicTypePtr.h>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pliant::topic {

/// A sample or type that cannot be decoded; what() names the member path and the reason.
class DecodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The DynamicType of `type_name` ("pliant::common::VectorStamped"), built from the complete
/// TypeObject registered by the IDL libraries linked into this program
/// (pliant::idl::TypeRegistry). Returns null and explains in *why (if given) when the type
/// is not one of the linked IDL types or its TypeObject cannot be turned into a DynamicType.
eprosima::fastrtps::types::DynamicType_ptr dynamic_type_for(const std::string& type_name, std::string* why = nullptr);

/// A JSON value that cannot be encoded as a sample; what() names the member path
/// ("inner.values[1]") and what was expected.
class EncodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Serialized sample <-> JSON for one type, compiled once from the DynamicType.
///
/// decode(), JSON mapping, members in declaration order:
///  - struct -> object; enum -> enumerator name; typedef -> its base type;
///  - sequence / array -> array (a multi-dimensional array nests one array per dimension);
///  - boolean -> true/false; octet and every integer width -> number (64-bit exact);
///  - float/double/long double -> number, except NaN and +-infinity, which JSON cannot hold:
///    they become the strings "nan", "inf", "-inf" so that a bad value stays visible;
///  - char -> one-character string; string -> string (bytes as sent; see to_json_line);
///    wchar / wstring -> UTF-8 string;
///  - map -> object if its keys are strings, else array of {"key": k, "value": v}.
///
/// encode() is its inverse (`pliant topic pub`): whatever decode() prints is accepted and
/// encodes to the same sample. It also accepts an enumerator's numeric value, a float given
/// as an integer, an integer written with a zero fraction (3.0), and a missing struct member,
/// which takes its zero value (0, false, "", empty sequence, first enumerator), like a
/// default-constructed sample. It refuses, naming the member path: unknown members, a value
/// of the wrong JSON kind, integers out of their type's range or with a fraction, an unknown
/// enumerator, a wrong array length, a sequence or string over its IDL bound, a char that is
/// not one byte (wchar: one code point), invalid UTF-8 in a wstring.
///
/// Unions, bitmasks and bitsets (used by no project IDL) are rejected when the codec is
/// built: fastddsgen 2.3 / Fast DDS 2.9 lose union cases on the way to the DynamicType.
class SampleCodec {
 public:
  /// Throws DecodeError if `type` is null or contains an unsupported kind.
  explicit SampleCodec(const eprosima::fastrtps::types::DynamicType_ptr& type);
  ~SampleCodec();
  SampleCodec(const SampleCodec&) = delete;
  SampleCodec& operator=(const SampleCodec&) = delete;

  /// `payload` is a whole serialized payload: the 4-byte encapsulation header (CDR big or
  /// little endian) and the sample. Throws DecodeError naming the member on truncated or
  /// malformed data (counts beyond the payload, unknown enumerator, other encapsulations).
  nlohmann::ordered_json decode(const std::uint8_t* payload, std::size_t size) const;

  /// The sample `value` describes as a whole serialized payload (plain CDR in host byte
  /// order with its encapsulation header), what the type's generated serializer would
  /// write. Throws EncodeError naming the member path.
  std::vector<std::uint8_t> encode(const nlohmann::ordered_json& value) const;

  const std::string& type_name() const;

  struct Node;  // the compiled plan (defined in the .cpp)

 private:
  const Node* compile(const eprosima::fastrtps::types::DynamicType_ptr& type, const std::string& path);
  std::deque<Node> nodes_;
  std::map<const void*, Node*> by_type_;
  const Node* root_ = nullptr;
  std::string type_name_;
};

/// One line of JSON (no newline). Invalid UTF-8 in strings (DDS strings are bytes) is replaced
/// by U+FFFD rather than aborting the output.
std::string to_json_line(const nlohmann::ordered_json& value);

/// The same value as a YAML block (no document marker, ends with a newline). Scalars keep
/// JSON spelling (strings double-quoted), arrays of scalars are written in flow style.
std::string to_yaml(const nlohmann::ordered_json& value);

}  // namespace pliant::topic

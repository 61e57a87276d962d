// Unit tests of pliant_topic's pure parts: the TypeObject-driven CDR <-> JSON codec on every
// IDL member kind (fed by and checked against the generated serializers, as remote writers
// and readers would), the YAML layout, the QoS matching rules, the rate meter and option
// parsing.

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "pliant/idl/pliant_echo_test_idl_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "tools/pliant/topic/graph.hpp"
#include "tools/pliant/topic/sample_json.hpp"
#include "tools/pliant/topic/options.hpp"
#include "tools/pliant/topic/qos_check.hpp"
#include "tools/pliant/topic/rate_meter.hpp"

namespace pliant::idl {
void link_pliant_echo_test_idl();
}

namespace pliant::topic {
namespace {

namespace types = eprosima::fastrtps::types;
using json = nlohmann::ordered_json;

// `sample` serialized by its generated type support, as a remote writer sends it.
template <class T>
std::vector<std::uint8_t> serialize(T& sample) {
  typename pliant::idl::TypeTraits<T>::PubSubType generated;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(generated.getSerializedSizeProvider(&sample)());
  EXPECT_TRUE(generated.serialize(&sample, &payload));
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

// The same, big endian (what a writer on a big-endian host sends).
template <class T>
std::vector<std::uint8_t> serialize_big_endian(T& sample) {
  std::vector<char> buffer(1 << 16);
  eprosima::fastcdr::FastBuffer fb(buffer.data(), buffer.size());
  eprosima::fastcdr::Cdr ser(fb, eprosima::fastcdr::Cdr::BIG_ENDIANNESS, eprosima::fastcdr::Cdr::DDS_CDR);
  ser.serialize_encapsulation();
  sample.serialize(ser);
  return std::vector<std::uint8_t>(buffer.begin(), buffer.begin() + static_cast<long>(ser.getSerializedDataLength()));
}

const SampleCodec& decoder_for(const std::string& type_name) {
  pliant::idl::link_pliant_echo_test_idl();
  static std::map<std::string, std::unique_ptr<SampleCodec>> decoders;
  auto& d = decoders[type_name];
  if (!d) {
    std::string why;
    auto type = dynamic_type_for(type_name, &why);
    if (!type) throw std::runtime_error(why);
    d = std::make_unique<SampleCodec>(type);
  }
  return *d;
}

template <class T>
json decode(T& sample) {
  const auto bytes = serialize(sample);
  return decoder_for(pliant::idl::TypeTraits<T>::name).decode(bytes.data(), bytes.size());
}

echo_test::AllKinds make_all_kinds() {
  echo_test::AllKinds s;
  s.name("unit-7");
  s.flag(true);
  s.byte_value(0xAB);
  s.letter('q');
  s.wide_letter(L'\u00e9');
  s.i16(-12345);
  s.u16(54321);
  s.i32(-2000000000);
  s.u32(4000000000u);
  s.i64(std::numeric_limits<std::int64_t>::min());
  s.u64(std::numeric_limits<std::uint64_t>::max());
  s.f32(1.5f);
  s.f64(-0.125);
  s.f128(2.25L);
  s.text("hello \"world\"");
  s.bounded_text("short");
  s.wide_text(L"gr\u00fc\u00df");
  s.mode(echo_test::Mode::MODE_RUNNING);
  s.alias_value(0.75);
  echo_test::Inner inner;
  inner.id(3);
  inner.label("in");
  inner.values({1.0, 2.0});
  s.inner(inner);
  s.doubles({0.5, 1.5, 2.5});
  s.bounded_doubles({9.0});
  echo_test::Inner a, b;
  a.id(10);
  a.label("a");
  a.values({0.1, 0.2});
  b.id(11);
  b.label("b");
  b.values({0.3, 0.4});
  s.inners({a, b});
  s.modes({echo_test::Mode::MODE_FAULT, echo_test::Mode::MODE_IDLE});
  s.strings({"x", "", "z"});
  s.bytes({0, 127, 255});
  s.nested_seq({{1, 2}, {}, {3}});
  s.triple({1.25, 2.5, 5.0});
  s.matrix({{{1, 2, 3}, {4, 5, 6}}});
  s.inner_array({b, a});
  s.mode_array({echo_test::Mode::MODE_IDLE, echo_test::Mode::MODE_FAULT});
  return s;
}

TEST(SampleJson, DecodesEveryMemberKindInDeclarationOrder) {
  auto sample = make_all_kinds();
  const json j = decode(sample);
  ASSERT_TRUE(j.is_object());
  // Declaration order, not alphabetical order.
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  ASSERT_EQ(keys.size(), 32u);
  EXPECT_EQ(keys.front(), "name");
  EXPECT_EQ(keys[5], "i16");
  EXPECT_EQ(keys[10], "u64");
  EXPECT_EQ(keys.back(), "empty");

  EXPECT_EQ(j["name"], "unit-7");
  EXPECT_EQ(j["flag"], true);
  EXPECT_EQ(j["byte_value"], 171);
  EXPECT_EQ(j["letter"], "q");
  EXPECT_EQ(j["wide_letter"], "\xc3\xa9");
  EXPECT_EQ(j["i16"], -12345);
  EXPECT_EQ(j["u16"], 54321);
  EXPECT_EQ(j["i32"], -2000000000);
  EXPECT_EQ(j["u32"], 4000000000u);
  EXPECT_EQ(j["i64"].get<std::int64_t>(), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(j["u64"].get<std::uint64_t>(), std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(j["f32"], 1.5);
  EXPECT_EQ(j["f64"], -0.125);
  EXPECT_EQ(j["f128"], 2.25);
  EXPECT_EQ(j["text"], "hello \"world\"");
  EXPECT_EQ(j["bounded_text"], "short");
  EXPECT_EQ(j["wide_text"], "gr\xc3\xbc\xc3\x9f");
  EXPECT_EQ(j["mode"], "MODE_RUNNING");
  EXPECT_EQ(j["alias_value"], 0.75);
  EXPECT_EQ(j["inner"], json::parse(R"({"id":3,"label":"in","values":[1.0,2.0]})"));
  EXPECT_EQ(j["doubles"], json::parse("[0.5,1.5,2.5]"));
  EXPECT_EQ(j["bounded_doubles"], json::parse("[9.0]"));
  EXPECT_EQ(j["inners"], json::parse(R"([{"id":10,"label":"a","values":[0.1,0.2]},
                                         {"id":11,"label":"b","values":[0.3,0.4]}])"));
  EXPECT_EQ(j["modes"], json::parse(R"(["MODE_FAULT","MODE_IDLE"])"));
  EXPECT_EQ(j["strings"], json::parse(R"(["x","","z"])"));
  EXPECT_EQ(j["bytes"], json::parse("[0,127,255]"));
  EXPECT_EQ(j["nested_seq"], json::parse("[[1,2],[],[3]]"));
  EXPECT_EQ(j["triple"], json::parse("[1.25,2.5,5.0]"));
  EXPECT_EQ(j["matrix"], json::parse("[[1,2,3],[4,5,6]]"));
  EXPECT_EQ(j["inner_array"][0]["label"], "b");
  EXPECT_EQ(j["inner_array"][1]["values"], json::parse("[0.1,0.2]"));
  EXPECT_EQ(j["mode_array"], json::parse(R"(["MODE_IDLE","MODE_FAULT"])"));
  EXPECT_EQ(j["empty"], json::array());
}

TEST(SampleJson, NonFiniteFloatsStayVisible) {
  auto sample = make_all_kinds();
  sample.f64(std::numeric_limits<double>::quiet_NaN());
  sample.f32(-std::numeric_limits<float>::infinity());
  sample.doubles({std::numeric_limits<double>::infinity(), 1.0});
  const json j = decode(sample);
  EXPECT_EQ(j["f64"], "nan");
  EXPECT_EQ(j["f32"], "-inf");
  EXPECT_EQ(j["doubles"], json::parse(R"(["inf",1.0])"));
}

TEST(SampleJson, Maps) {
  echo_test::Maps m;
  m.gains({{"kp", 2.0}, {"ki", 0.5}});
  m.names({{7, "seven"}, {-1, "minus one"}});
  const json j = decode(m);
  EXPECT_EQ(j["gains"], json::parse(R"({"ki":0.5,"kp":2.0})"));
  EXPECT_EQ(j["names"], json::parse(R"([{"key":-1,"value":"minus one"},{"key":7,"value":"seven"}])"));
}

TEST(SampleJson, UnionsAreRefusedWithAReason) {
  pliant::idl::link_pliant_echo_test_idl();
  auto type = dynamic_type_for("pliant::echo_test::WithUnion");
  ASSERT_TRUE(type);
  try {
    SampleCodec d(type);
    ADD_FAILURE() << "a union type was accepted";
  } catch (const DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("choice: unions"), std::string::npos) << e.what();
  }
}

TEST(SampleJson, BigEndianPayloads) {
  auto sample = make_all_kinds();
  const auto be = serialize_big_endian(sample);
  ASSERT_EQ(be[1], 0);  // CDR_BE
  const auto& d = decoder_for("pliant::echo_test::AllKinds");
  const auto le = serialize(sample);
  EXPECT_EQ(d.decode(be.data(), be.size()), d.decode(le.data(), le.size()));
}

TEST(SampleJson, MalformedPayloadsNameTheMember) {
  common::VectorStamped v;
  v.header().frame_id("world");
  v.data({1.0, 2.0, 3.0});
  auto bytes = serialize(v);
  const auto& d = decoder_for("pliant::common::VectorStamped");
  auto message = [&](const std::vector<std::uint8_t>& b) {
    try {
      d.decode(b.data(), b.size());
    } catch (const DecodeError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto truncated = bytes;
  truncated.resize(bytes.size() - 4);
  EXPECT_NE(message(truncated).find("data[2]: payload truncated"), std::string::npos) << message(truncated);
  auto huge_count = bytes;
  // data's element count sits after the header: 4 (encapsulation) + 8 + 4 + 6 + pad 6 + 8.
  huge_count[36] = 0xff;
  huge_count[37] = 0xff;
  EXPECT_NE(message(huge_count).find("data: count"), std::string::npos) << message(huge_count);
  EXPECT_NE(message({0, 1}).find("no encapsulation header"), std::string::npos);
  EXPECT_NE(message({0, 3, 0, 0}).find("not plain CDR"), std::string::npos);

  system::ComponentStatus s;
  s.state(system::LifecycleState::FAILED);
  auto status = serialize(s);
  const auto& sd = decoder_for("pliant::system::ComponentStatus");
  // name, type, deployment, host: 4 empty strings of 5 bytes each (4 + NUL), padded; pid; state.
  const std::size_t state_at = 4 + 8 + 8 + 8 + 5 + 3 + 4;
  ASSERT_EQ(status[state_at], 4);
  status[state_at] = 9;
  try {
    sd.decode(status.data(), status.size());
    ADD_FAILURE() << "an unknown enumerator was accepted";
  } catch (const DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("state: 9 is not an enumerator of LifecycleState"),
              std::string::npos)
        << e.what();
  }
}

TEST(SampleJson, LargeSequencesDecodeInLinearTime) {
  // 8 MB: Fast DDS 2.9 DynamicData needed 77 s to free such a sample; the decoder must not
  // depend on the number of elements beyond linearly.
  common::VectorStamped v;
  v.data(std::vector<double>(1'000'000, 0.25));
  const auto bytes = serialize(v);
  const auto& d = decoder_for("pliant::common::VectorStamped");
  const auto start = std::chrono::steady_clock::now();
  const json j = d.decode(bytes.data(), bytes.size());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(j["data"].size(), 1'000'000u);
  EXPECT_EQ(j["data"][999'999], 0.25);
  EXPECT_LT(s, 2.0) << "decoding 1M doubles took " << s << " s";
}

TEST(SampleJson, DecodesProjectTypes) {
  common::VectorStamped v;
  v.header().stamp_ns(1234567890123);
  v.header().frame_id("world");
  v.header().seq(42);
  v.data({0.0, 1e-300, -7.5});
  const json j = decode(v);
  EXPECT_EQ(j, json::parse(R"({"header":{"stamp_ns":1234567890123,"frame_id":"world","seq":42},
                               "data":[0.0,1e-300,-7.5]})"));
}

TEST(SampleJson, DecodesKeyedStatusWithEnumAndStringSequence) {
  system::ComponentStatus s;
  s.name("talker");
  s.type("test_talker");
  s.pid(77);
  s.state(system::LifecycleState::ACTIVE);
  s.heartbeat(9);
  s.unmatched_inputs({"in (chatter)"});
  const json j = decode(s);
  EXPECT_EQ(j["name"], "talker");
  EXPECT_EQ(j["state"], "ACTIVE");
  EXPECT_EQ(j["unmatched_inputs"], json::parse(R"x(["in (chatter)"])x"));
}

TEST(SampleJson, UnknownTypeIsExplained) {
  EXPECT_THROW(SampleCodec(eprosima::fastrtps::types::DynamicType_ptr()), DecodeError);
  std::string why;
  EXPECT_FALSE(dynamic_type_for("pliant::nope::Missing", &why));
  EXPECT_NE(why.find("pliant::nope::Missing"), std::string::npos) << why;
  EXPECT_NE(why.find("not one of the"), std::string::npos) << why;
}

TEST(SampleJson, JsonLineReplacesInvalidUtf8) {
  const json j = {{"s", std::string("a\xff" "b")}};
  EXPECT_EQ(to_json_line(j), "{\"s\":\"a\xef\xbf\xbd" "b\"}");
}

TEST(SampleJson, YamlBlockLayout) {
  const json j = json::parse(R"({"header":{"seq":3,"frame_id":"w"},"data":[1.5,2],
                                 "items":[{"id":1,"tags":["a"]},{"id":2,"tags":[]}],
                                 "grid":[[1,2],[3]],"empty":{},"odd key":"x\ny"})");
  EXPECT_EQ(to_yaml(j),
            "header:\n"
            "  seq: 3\n"
            "  frame_id: \"w\"\n"
            "data: [1.5, 2]\n"
            "items:\n"
            "  - id: 1\n"
            "    tags: [\"a\"]\n"
            "  - id: 2\n"
            "    tags: []\n"
            "grid:\n"
            "  - [1, 2]\n"
            "  - [3]\n"
            "empty: {}\n"
            "\"odd key\": \"x\\ny\"\n");
}

// ---------------------------------------------------------------------------------------
Endpoint writer(Reliability r, Durability d) {
  Endpoint e;
  e.kind = EndpointKind::kWriter;
  e.guid = "w";
  e.type = "T";
  e.qos.reliability = r;
  e.qos.durability = d;
  return e;
}
Endpoint reader(Reliability r, Durability d) {
  Endpoint e = writer(r, d);
  e.kind = EndpointKind::kReader;
  e.guid = "r";
  return e;
}

TEST(QosCheck, CompatiblePairsHaveNoReasons) {
  EXPECT_TRUE(incompatibilities(writer(Reliability::kReliable, Durability::kTransientLocal),
                                reader(Reliability::kBestEffort, Durability::kVolatile))
                  .empty());
  EXPECT_TRUE(incompatibilities(writer(Reliability::kReliable, Durability::kVolatile),
                                reader(Reliability::kReliable, Durability::kVolatile))
                  .empty());
}

TEST(QosCheck, EachRequestOfferedViolationIsNamed) {
  auto has = [](const std::vector<std::string>& reasons, const std::string& word) {
    for (const auto& r : reasons) {
      if (r.find(word) != std::string::npos) return true;
    }
    return false;
  };
  auto w = writer(Reliability::kBestEffort, Durability::kVolatile);
  auto r = reader(Reliability::kReliable, Durability::kTransientLocal);
  auto reasons = incompatibilities(w, r);
  EXPECT_EQ(reasons.size(), 2u);
  EXPECT_TRUE(has(reasons, "BEST_EFFORT writer cannot serve a RELIABLE reader"));
  EXPECT_TRUE(has(reasons, "VOLATILE writer cannot serve a TRANSIENT_LOCAL reader"));

  w = writer(Reliability::kReliable, Durability::kVolatile);
  r = reader(Reliability::kReliable, Durability::kVolatile);
  w.qos.deadline_ns = 200'000'000;
  r.qos.deadline_ns = 100'000'000;
  EXPECT_TRUE(has(incompatibilities(w, r), "deadline: writer offers 0.2 s but reader requests 0.1 s"));
  w.qos.deadline_ns.reset();  // infinite offered, finite requested
  EXPECT_TRUE(has(incompatibilities(w, r), "deadline: writer offers inf"));
  r.qos.deadline_ns.reset();
  EXPECT_TRUE(incompatibilities(w, r).empty());

  w.type = "A";
  r.type = "B";
  EXPECT_TRUE(has(incompatibilities(w, r), "type name mismatch: writer has A, reader has B"));
  r.type = "A";
  r.keyed = true;
  EXPECT_TRUE(has(incompatibilities(w, r), "topic kind mismatch"));
  r.keyed = false;
  w.qos.ownership = Ownership::kExclusive;
  EXPECT_TRUE(has(incompatibilities(w, r), "ownership"));
  w.qos.ownership = Ownership::kShared;
  r.qos.liveliness = Liveliness::kManualByTopic;
  EXPECT_TRUE(has(incompatibilities(w, r), "liveliness: writer offers AUTOMATIC"));
  r.qos.liveliness = Liveliness::kAutomatic;
  r.qos.liveliness_lease_ns = 1'000'000'000;
  EXPECT_TRUE(has(incompatibilities(w, r), "lease"));
  r.qos.liveliness_lease_ns.reset();
  w.qos.partitions = {"arm"};
  EXPECT_TRUE(has(incompatibilities(w, r), "partition"));
  r.qos.partitions = {"x", "arm"};
  EXPECT_TRUE(incompatibilities(w, r).empty());
}

TEST(QosCheck, ToolReaderMatchesEveryWriter) {
  const auto latched = writer(Reliability::kReliable, Durability::kTransientLocal);
  const auto sensor = writer(Reliability::kBestEffort, Durability::kVolatile);
  auto q = matching_reader_qos({latched});
  EXPECT_EQ(q.reliability, Reliability::kReliable);
  EXPECT_EQ(q.durability, Durability::kTransientLocal);
  EXPECT_EQ(q.ownership, Ownership::kShared);
  q = matching_reader_qos({latched, sensor});
  EXPECT_EQ(q.reliability, Reliability::kBestEffort);
  EXPECT_EQ(q.durability, Durability::kVolatile);
  for (const auto& w : {latched, sensor}) {
    Endpoint r;
    r.kind = EndpointKind::kReader;
    r.type = "T";
    r.qos = q;
    EXPECT_TRUE(incompatibilities(w, r).empty());
  }
  auto in_partition = latched;
  in_partition.qos.partitions = {"p"};
  q = matching_reader_qos({in_partition, latched});
  EXPECT_EQ(q.partitions, (std::vector<std::string>{"p", ""}));
}

// ------------------------------------------------------------------ JSON -> CDR (topic pub)
// What `echo` prints, `pub` accepts: encoding the decoded JSON gives back the very bytes the
// generated serializer wrote, and the generated deserializer reads them into the same sample.
// `exact`: the payloads must be equal byte for byte. Not for types with a long double: the
// generated serializer copies its 6 unused bytes (x87: 10 value bytes in 16) from memory.
template <class T>
void expect_round_trip(T& sample, bool exact = true) {
  const auto bytes = serialize(sample);
  const auto& codec = decoder_for(pliant::idl::TypeTraits<T>::name);
  const json j = codec.decode(bytes.data(), bytes.size());
  const auto encoded = codec.encode(j);
  ASSERT_EQ(encoded.size(), bytes.size()) << to_json_line(j);
  if (exact) {
    EXPECT_EQ(encoded, bytes) << to_json_line(j);
  }
  EXPECT_EQ(to_json_line(codec.decode(encoded.data(), encoded.size())), to_json_line(j));
  typename pliant::idl::TypeTraits<T>::PubSubType generated;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(encoded.size()));
  std::copy(encoded.begin(), encoded.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(encoded.size());
  T back;
  ASSERT_TRUE(generated.deserialize(&payload, &back));
  const auto again = serialize(back);
  EXPECT_EQ(to_json_line(codec.decode(again.data(), again.size())), to_json_line(j));
}

std::string encode_error(const std::string& type_name, const std::string& text) {
  try {
    decoder_for(type_name).encode(json::parse(text));
  } catch (const EncodeError& e) {
    return e.what();
  }
  return "no error";
}

TEST(SampleJsonEncode, EveryMemberKindRoundTrips) {
  auto sample = make_all_kinds();
  expect_round_trip(sample, /*exact=*/false);
  sample.f64(std::numeric_limits<double>::quiet_NaN());
  sample.f32(-std::numeric_limits<float>::infinity());
  sample.f128(std::numeric_limits<long double>::infinity());
  sample.doubles({std::numeric_limits<double>::infinity(), 1.0});
  const auto bytes = serialize(sample);
  const auto& codec = decoder_for("pliant::echo_test::AllKinds");
  const json j = codec.decode(bytes.data(), bytes.size());
  const auto encoded = codec.encode(j);
  // NaN != NaN: compare what both payloads decode to.
  EXPECT_EQ(to_json_line(codec.decode(encoded.data(), encoded.size())), to_json_line(j));
  echo_test::Maps m;
  m.gains({{"kp", 2.0}, {"ki", 0.5}});
  m.names({{7, "seven"}, {-1, "minus one"}});
  expect_round_trip(m);
  system::ComponentStatus s;
  s.name("talker");
  s.state(system::LifecycleState::ACTIVE);
  s.unmatched_inputs({"in (chatter)"});
  s.port_faults({system::PortFaults()});
  expect_round_trip(s);
}

TEST(SampleJsonEncode, MissingMembersAreZeroAndLooserSpellingsAreAccepted) {
  const auto& codec = decoder_for("pliant::echo_test::AllKinds");
  echo_test::AllKinds zero;
  const auto zero_bytes = serialize(zero);
  const auto from_empty = codec.encode(json::object());
  EXPECT_EQ(codec.decode(from_empty.data(), from_empty.size()), codec.decode(zero_bytes.data(), zero_bytes.size()));
  EXPECT_EQ(from_empty.size(), zero_bytes.size());
  const auto bytes = codec.encode(json::parse(R"({"mode": 2, "f64": 3, "i32": 4.0, "inner": {"id": 5}})"));
  const json j = codec.decode(bytes.data(), bytes.size());
  EXPECT_EQ(j["mode"], "MODE_FAULT");
  EXPECT_EQ(j["f64"], 3.0);
  EXPECT_EQ(j["i32"], 4);
  EXPECT_EQ(j["inner"], json::parse(R"({"id":5,"label":"","values":[0.0,0.0]})"));
  EXPECT_EQ(j["mode_array"], json::parse(R"(["MODE_IDLE","MODE_IDLE"])"));
  EXPECT_EQ(j["matrix"], json::parse("[[0,0,0],[0,0,0]]"));
}

TEST(SampleJsonEncode, BadValuesNameTheMemberPath) {
  const std::string t = "pliant::echo_test::AllKinds";
  auto expect_error = [&](const std::string& text, const std::string& expected) {
    const std::string message = encode_error(t, text);
    EXPECT_NE(message.find(expected), std::string::npos) << text << " -> " << message;
  };
  expect_error(R"({"bogus": 1})", "bogus: pliant::echo_test::AllKinds has no member 'bogus' (members: name, flag,");
  expect_error(R"({"inner": {"extra": 1}})", "inner.extra: ");
  expect_error(R"({"inner": {"extra": 1}})", "has no member 'extra' (members: id, label, values)");
  expect_error(R"({"inner": {"values": [1, "x"]}})", "inner.values[1]: expected a number");
  expect_error(R"({"flag": 1})", "flag: expected true or false (boolean), got number 1");
  expect_error(R"({"u16": 70000})", "u16: 70000 is outside the range of uint16 (0..65535)");
  expect_error(R"({"u32": -1})", "u32: -1 is outside the range of uint32");
  expect_error(R"({"i64": 9223372036854775808})", "i64: 9223372036854775808 is outside the range of int64");
  expect_error(R"({"byte_value": 256})", "byte_value: 256 is outside the range of octet (0..255)");
  expect_error(R"({"i32": 1.5})", "i32: 1.5 is not a whole number (int32)");
  expect_error(R"({"f32": 1e300})", "f32: 1e+300 is outside the range of float");
  expect_error(R"({"f64": "fast"})", R"(f64: expected a number or "nan", "inf", "-inf" (double), got string "fast")");
  expect_error(R"({"mode": "MODE_X"})", R"(mode: "MODE_X" is not an enumerator of)");
  expect_error(R"({"mode": 7})", "one of: MODE_IDLE, MODE_RUNNING, MODE_FAULT");
  expect_error(R"({"letter": "ab"})", "letter: a char is one byte, got the 2-byte string");
  expect_error(R"({"wide_letter": "\u00e9\u00e9"})", "wide_letter: a wchar is one character, got 2");
  expect_error(R"({"text": 5})", "text: expected a string (string), got number 5");
  expect_error(R"({"text": "a\u0000b"})", "text: a string cannot hold a NUL character");
  expect_error(R"({"bounded_text": "123456789"})", "bounded_text: 9 characters exceed the bound 8");
  expect_error(R"({"bounded_doubles": [1, 2, 3, 4, 5]})", "bounded_doubles: 5 elements exceed the bound 4");
  expect_error(R"({"triple": [1, 2]})", "triple: expected an array of 3 element(s) (dimension 1 of");
  expect_error(R"({"matrix": [[1, 2, 3], [4, 5]]})", "matrix: expected an array of 3 element(s) (dimension 2");
  expect_error(R"({"inner_array": [{}, {"id": "x"}]})", "inner_array[1].id: expected a whole number (int32)");
  expect_error(R"({"nested_seq": [[1], [2, true]]})", "nested_seq[1][1]: expected a whole number");
  expect_error(R"({"inners": {}})", "inners: expected an array");
  expect_error(R"([1])", "<sample>: expected an object (pliant::echo_test::AllKinds), got array");
  EXPECT_NE(encode_error("pliant::echo_test::Maps", R"({"names": [{"key": 1}]})").find("names[0]: expected an object"),
            std::string::npos);
  // Unbounded strings and sequences take more than the builder's default bounds.
  EXPECT_EQ(encode_error(t, json{{"text", std::string(1000, 'a')}, {"doubles", std::vector<double>(500, 1.0)}}.dump()),
            "no error");
}

TEST(QosCheck, ToolWriterQosIsAcceptedByEveryReader) {
  auto latched = reader(Reliability::kReliable, Durability::kTransientLocal);
  latched.qos.partitions = {"arm"};
  auto sensor = reader(Reliability::kBestEffort, Durability::kVolatile);
  sensor.qos.deadline_ns = 100'000'000;
  sensor.qos.liveliness = Liveliness::kManualByParticipant;
  sensor.qos.liveliness_lease_ns = 2'000'000'000;
  const std::vector<Endpoint> readers{latched, sensor};
  auto w = writer(Reliability::kReliable, Durability::kTransientLocal);
  w.qos = matching_writer_qos(readers);
  for (const auto& r : readers) EXPECT_TRUE(incompatibilities(w, r).empty()) << incompatibilities(w, r).front();
  EXPECT_EQ(w.qos.partitions, (std::vector<std::string>{"arm", ""}));
  auto exclusive = latched;
  exclusive.qos.ownership = Ownership::kExclusive;
  EXPECT_EQ(matching_writer_qos({exclusive}).ownership, Ownership::kExclusive);
  EXPECT_EQ(matching_writer_qos({exclusive, sensor}).ownership, Ownership::kShared);
}

// ---------------------------------------------------------------------------------------
TEST(RateMeter, RatePeriodAndBandwidthOverTheWindow) {
  RateMeter m(5);
  EXPECT_FALSE(m.stats().valid);
  // 10 Hz with alternating 90/110 ms periods, 1000-byte samples.
  std::int64_t t = 1'000'000'000;
  for (int i = 0; i < 9; ++i) {
    m.add(t, 1000);
    t += (i % 2 ? 110'000'000 : 90'000'000);
  }
  const RateStats s = m.stats();
  EXPECT_TRUE(s.valid);
  EXPECT_EQ(s.total, 9u);
  EXPECT_EQ(s.window, 5u);
  EXPECT_NEAR(s.rate_hz, 10.0, 1e-9);
  EXPECT_NEAR(s.period_mean_s, 0.1, 1e-12);
  EXPECT_NEAR(s.period_min_s, 0.09, 1e-12);
  EXPECT_NEAR(s.period_max_s, 0.11, 1e-12);
  EXPECT_NEAR(s.period_std_s, 0.01, 1e-9);
  EXPECT_NEAR(s.bytes_per_s, 10'000.0, 1e-6);
  EXPECT_EQ(s.size_min_bytes, 1000u);
}

TEST(RateMeter, WindowForgetsOldArrivals) {
  RateMeter m(3);
  m.add(0, 10);
  m.add(1'000'000'000, 10);  // 1 Hz...
  m.add(1'500'000'000, 100);
  m.add(1'600'000'000, 100);  // ...then 10 Hz: only the last 3 arrivals count
  const RateStats s = m.stats();
  EXPECT_NEAR(s.rate_hz, 2.0 / 0.6, 1e-9);
  EXPECT_NEAR(s.bytes_per_s, 200 / 0.6, 1e-6);
  EXPECT_EQ(s.size_max_bytes, 100u);
}

TEST(RateMeter, DegenerateInputs) {
  EXPECT_THROW(RateMeter(1), std::invalid_argument);
  RateMeter m(10);
  m.add(5, 1);
  m.add(5, 1);  // same tick: no rate can be stated
  EXPECT_FALSE(m.stats().valid);
  m.add(3, 1);  // back in time: clamped
  EXPECT_FALSE(m.stats().valid);
  m.add(1'000'000'005, 1);
  EXPECT_TRUE(m.stats().valid);
  EXPECT_NEAR(m.stats().rate_hz, 3.0, 1e-9);
}

// ---------------------------------------------------------------------------------------
TEST(Options, ParsesAndRejects) {
  const std::vector<OptionSpec> spec{{"--count", true}, {"--once", false}, {"--domain", true}};
  auto a = ParsedArgs::parse({"echo", "--count=3", "chatter", "--once"}, spec);
  EXPECT_EQ(a.positionals(), (std::vector<std::string>{"echo", "chatter"}));
  EXPECT_EQ(a.get_int("--count", 0, 1, 10), 3);
  EXPECT_TRUE(a.has("--once"));
  EXPECT_THROW(ParsedArgs::parse({"--bogus"}, spec), UsageError);
  EXPECT_THROW(ParsedArgs::parse({"--count"}, spec), UsageError);
  EXPECT_THROW(ParsedArgs::parse({"--once=1"}, spec), UsageError);
  EXPECT_THROW(ParsedArgs::parse({"--count", "1", "--count", "2"}, spec), UsageError);
  EXPECT_THROW(ParsedArgs::parse({"--count", "x"}, spec).get_int("--count", 0, 0, 9), UsageError);
  EXPECT_THROW(ParsedArgs::parse({"--count", "12"}, spec).get_int("--count", 0, 0, 9), UsageError);
}

TEST(Options, DomainFromEnvironment) {
  const auto spec = common_option_specs();
  ::setenv("PLIANT_DOMAIN", "42", 1);
  EXPECT_EQ(common_options(ParsedArgs::parse({}, spec)).domain, 42);
  EXPECT_EQ(common_options(ParsedArgs::parse({"--domain", "7"}, spec)).domain, 7);
  ::setenv("PLIANT_DOMAIN", "300", 1);
  EXPECT_THROW(common_options(ParsedArgs::parse({}, spec)), UsageError);
  ::unsetenv("PLIANT_DOMAIN");
  EXPECT_EQ(common_options(ParsedArgs::parse({}, spec)).domain, 0);
  EXPECT_THROW(common_options(ParsedArgs::parse({"--wait", "-1"}, spec)), UsageError);
}

}  // namespace
}  // namespace pliant::topic

#pragma once
// A TopicDataType that stands in for any writer's or reader's type by name. For `hz`/`bw` it
// keeps only the size of the serialized payload (nothing is decoded or copied, so measuring
// an 8 MB image stream costs no more than a 100-byte one); for `echo` it also keeps the
// bytes, which SampleCodec turns into JSON; for `pub` it sends bytes SampleCodec encoded.

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pliant::topic {

/// What RawPayloadType "deserializes" into.
struct RawSample {
  std::size_t payload_bytes = 0;    ///< CDR payload length, including the 4-byte encapsulation header
  std::vector<std::uint8_t> bytes;  ///< the payload itself (encapsulation header included), if the type keeps bytes
};

class RawPayloadType : public eprosima::fastdds::dds::TopicDataType {
 public:
  /// `type_name` must be the writers' type name (DDS matches on it); `keyed` their topic kind
  /// (a keyed writer never matches an unkeyed reader). `size_hint` is the reader's initial
  /// payload allocation (a writer's: its payload size; at least the encoded sample); larger
  /// received samples grow it. `keep_bytes`: copy each payload into
  /// RawSample::bytes. `key_type`: the generated type support of `type_name`, if this
  /// program links it, used to compute instance keys of keyed topics (may be empty).
  RawPayloadType(const std::string& type_name, bool keyed, std::uint32_t size_hint, bool keep_bytes,
                 eprosima::fastdds::dds::TypeSupport key_type = {});

  /// Sends RawSample::bytes as they are; fails if they do not fit the payload.
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  /// The reader's history needs a key for every sample of a keyed topic whose writer did not
  /// send the key hash inline (Fast DDS 2.9 asserts otherwise). With `key_type` the real key;
  /// without, one fixed key: all instances share one history, which only hz/bw can accept.
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5 = false) override;

 private:
  bool keep_bytes_;
  eprosima::fastdds::dds::TypeSupport key_type_;
};

}  // namespace pliant::topic

#include "tools/pliant/topic/raw_type.hpp"

#include <algorithm>

namespace pliant::topic {

RawPayloadType::RawPayloadType(const std::string& type_name, bool keyed, std::uint32_t size_hint, bool keep_bytes,
                               eprosima::fastdds::dds::TypeSupport key_type)
    : keep_bytes_(keep_bytes), key_type_(keyed ? std::move(key_type) : eprosima::fastdds::dds::TypeSupport()) {
  setName(type_name.c_str());
  m_typeSize = size_hint;
  m_isGetKeyDefined = keyed;
  // Announcing no type information makes DDS match on the type name alone; announcing a
  // TypeObject we do not have would make matching fail.
  auto_fill_type_object(false);
  auto_fill_type_information(false);
}

bool RawPayloadType::serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) {
  const auto& bytes = static_cast<RawSample*>(data)->bytes;
  // The bytes are a whole payload, encapsulation header included (SampleCodec::encode).
  if (bytes.size() < 4 || bytes.size() > payload->max_size) return false;
  std::copy(bytes.begin(), bytes.end(), payload->data);
  payload->length = static_cast<std::uint32_t>(bytes.size());
  payload->encapsulation = bytes[1] == 1 ? CDR_LE : CDR_BE;
  return true;
}

bool RawPayloadType::deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) {
  auto* sample = static_cast<RawSample*>(data);
  sample->payload_bytes = payload->length;
  // getKey works on the deserialized sample: keyed types need the bytes too.
  if (keep_bytes_ || key_type_) sample->bytes.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<uint32_t()> RawPayloadType::getSerializedSizeProvider(void* data) {
  const auto size = data ? static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()) : m_typeSize;
  return [size] { return size; };
}

void* RawPayloadType::createData() { return new RawSample(); }

void RawPayloadType::deleteData(void* data) { delete static_cast<RawSample*>(data); }

bool RawPayloadType::getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5) {
  if (!key_type_) {
    *handle = eprosima::fastrtps::rtps::InstanceHandle_t();
    handle->value[15] = 1;  // any defined handle: "unknown" would be rejected
    return true;
  }
  const auto& bytes = static_cast<RawSample*>(data)->bytes;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::copy(bytes.begin(), bytes.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(bytes.size());
  void* sample = key_type_->createData();
  const bool ok = key_type_->deserialize(&payload, sample) && key_type_->getKey(sample, handle, force_md5);
  key_type_->deleteData(sample);
  return ok;
}

}  // namespace pliant::topic

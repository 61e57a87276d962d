#include "pliant/runtime/ports.hpp"

namespace pliant::runtime {

const char* to_string(PortFault fault) {
  switch (fault) {
    case PortFault::kIncompatibleQos: return "incompatible_qos";
    case PortFault::kSampleLost: return "samples_lost";
    case PortFault::kSampleRejected: return "samples_rejected";
    case PortFault::kDeadlineMissed: return "deadlines_missed";
    case PortFault::kWriteFailure: return "write_failures";
    case PortFault::kNotPublished: return "not_published";
  }
  return "?";
}

std::string qos_policy_name(eprosima::fastdds::dds::QosPolicyId_t id) {
  namespace d = eprosima::fastdds::dds;
  switch (id) {
    case d::DURABILITY_QOS_POLICY_ID: return "DURABILITY_QOS_POLICY";
    case d::PRESENTATION_QOS_POLICY_ID: return "PRESENTATION_QOS_POLICY";
    case d::DEADLINE_QOS_POLICY_ID: return "DEADLINE_QOS_POLICY";
    case d::LATENCYBUDGET_QOS_POLICY_ID: return "LATENCYBUDGET_QOS_POLICY";
    case d::OWNERSHIP_QOS_POLICY_ID: return "OWNERSHIP_QOS_POLICY";
    case d::LIVELINESS_QOS_POLICY_ID: return "LIVELINESS_QOS_POLICY";
    case d::PARTITION_QOS_POLICY_ID: return "PARTITION_QOS_POLICY";
    case d::RELIABILITY_QOS_POLICY_ID: return "RELIABILITY_QOS_POLICY";
    case d::DESTINATIONORDER_QOS_POLICY_ID: return "DESTINATIONORDER_QOS_POLICY";
    case d::DATAREPRESENTATION_QOS_POLICY_ID: return "DATAREPRESENTATION_QOS_POLICY";
    case d::TYPECONSISTENCYENFORCEMENT_QOS_POLICY_ID: return "TYPECONSISTENCYENFORCEMENT_QOS_POLICY";
    case d::DISABLEPOSITIVEACKS_QOS_POLICY_ID: return "DISABLEPOSITIVEACKS_QOS_POLICY";
    default: return "QOS_POLICY_" + std::to_string(static_cast<int>(id));
  }
}

}  // namespace pliant::runtime

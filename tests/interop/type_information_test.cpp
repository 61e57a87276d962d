// The participant profile property pliant.type_information (components/runtime/src/dds.cpp):
// whether the types a DdsContext registers announce their XTypes TypeInformation in discovery.
// Off by default (Cyclone DDS 0.10 drops every endpoint carrying Fast DDS 2.9's); the type
// objects stay registered and announced either way. What Cyclone then sees on the wire is pinned
// by cyclone_interop_test. The property pliant.system_type_objects: the framework's own types
// (pliant::system) announce no TypeObject unless it is "announce". Fast DDS profiles are process-global, so every case uses the one file
// written below, or the shipped one by name; domain 181.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "pliant/idl/common_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/dds.hpp"

namespace {

namespace fs = std::filesystem;
using pliant::runtime::DdsContext;
using pliant::runtime::DdsError;
using pliant::runtime::DdsOptions;

constexpr int kDomain = 181;

std::string participant_profile(const std::string& name, const std::string& value,
                                const std::string& system_type_objects = "") {
  std::string props;
  if (!value.empty()) {
    props = "<propertiesPolicy><properties><property><name>pliant.type_information</name><value>" + value +
            "</value></property>" +
            (system_type_objects.empty() ? std::string()
                                         : "<property><name>pliant.system_type_objects</name><value>" +
                                               system_type_objects + "</value></property>") +
            "</properties></propertiesPolicy>";
  }
  return "<participant profile_name=\"" + name + "\"><rtps>" + props + "</rtps></participant>\n";
}

/// One profiles file per process: shm+udp = an unknown value, udp = announce (system type
/// objects too), shm = no property.
const std::string& test_profiles() {
  static const std::string path = [] {
    const fs::path p = fs::temp_directory_path() / ("pliant_type_information_" + std::to_string(::getpid()) + ".xml");
    std::ofstream(p) << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                        "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\"><profiles>\n"
                     << participant_profile("pliant_participant", "maybe")
                     << participant_profile("pliant_participant_udp", "announce", "announce")
                     << participant_profile("pliant_participant_shm", "")
                     << "<data_writer profile_name=\"reliable\" is_default_profile=\"true\"/>\n"
                        "</profiles></dds>\n";
    return p.string();
  }();
  return path;
}

DdsOptions options(const std::string& transport) {
  DdsOptions o;
  o.domain = kDomain;
  o.profiles_file = test_profiles();
  o.transport = transport;
  return o;
}

/// The flags Fast DDS reads when it announces the writers and readers of the type.
struct Announced {
  bool type_information;
  bool type_object;
};
Announced announced(DdsContext& dds) {
  dds.topic<pliant::common::VectorStamped>("type_information_test");
  const auto type = dds.participant()->find_type("pliant::common::VectorStamped");
  EXPECT_TRUE(type.get() != nullptr);
  if (!type.get()) return {true, false};
  return {type->auto_fill_type_information(), type->auto_fill_type_object()};
}

/// The same flags for a framework type (pliant::system) on its topic.
Announced announced_system(DdsContext& dds) {
  dds.topic<pliant::system::ComponentStatus>("pliant/status");
  const auto type = dds.participant()->find_type("pliant::system::ComponentStatus");
  EXPECT_TRUE(type.get() != nullptr);
  if (!type.get()) return {true, true};
  return {type->auto_fill_type_information(), type->auto_fill_type_object()};
}

TEST(TypeInformation, AbsentPropertyMeansOffAndTypeObjectsStay) {
  DdsContext dds(options("shm"));
  const Announced a = announced(dds);
  EXPECT_FALSE(a.type_information);
  EXPECT_TRUE(a.type_object);
  // The framework's own types announce none (pliant.system_type_objects absent: off).
  const Announced s = announced_system(dds);
  EXPECT_FALSE(s.type_information);
  EXPECT_FALSE(s.type_object);
}

TEST(TypeInformation, AnnounceRestoresFastDdsDefault) {
  DdsContext dds(options("udp"));
  const Announced a = announced(dds);
  EXPECT_TRUE(a.type_information);
  EXPECT_TRUE(a.type_object);
  const Announced s = announced_system(dds);
  EXPECT_TRUE(s.type_information);
  EXPECT_TRUE(s.type_object);
}

TEST(TypeInformation, AnUnknownValueIsRefusedNamingProfileAndValue) {
  try {
    DdsContext dds(options("shm+udp"));
    FAIL() << "a participant was created with pliant.type_information=maybe";
  } catch (const DdsError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("participant profile 'pliant_participant' in '" + test_profiles() + "'"), std::string::npos)
        << what;
    EXPECT_NE(what.find("pliant.type_information is 'maybe', expected off or announce"), std::string::npos) << what;
  }
}

}  // namespace

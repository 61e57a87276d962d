#include "tools/pliant/qos_profiles.hpp"

#include <tinyxml2.h>

#include <functional>

namespace pliant::deployment {

std::optional<QosProfiles> load_qos_profiles(const std::string& path, std::string* error) {
  tinyxml2::XMLDocument doc;
  const tinyxml2::XMLError rc = doc.LoadFile(path.c_str());
  if (rc == tinyxml2::XML_ERROR_FILE_NOT_FOUND || rc == tinyxml2::XML_ERROR_FILE_COULD_NOT_BE_OPENED ||
      rc == tinyxml2::XML_ERROR_FILE_READ_ERROR) {
    if (error) *error = path + ": cannot read QoS profiles file";
    return std::nullopt;
  }
  if (rc != tinyxml2::XML_SUCCESS) {
    if (error) *error = path + ":" + std::to_string(doc.ErrorLineNum()) + ": malformed XML (" + doc.ErrorName() + ")";
    return std::nullopt;
  }
  QosProfiles profiles;
  profiles.file = path;
  // Profiles may sit under <dds><profiles> or a bare <profiles>; walking the whole tree
  // accepts both without caring about the wrapper.
  std::function<void(const tinyxml2::XMLElement*)> walk = [&](const tinyxml2::XMLElement* e) {
    const std::string tag = e->Name();
    if (const char* name = e->Attribute("profile_name")) {
      if (tag == "data_writer" || tag == "publisher") profiles.writers.insert(name);
      if (tag == "data_reader" || tag == "subscriber") profiles.readers.insert(name);
    }
    for (const auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) walk(c);
  };
  if (const auto* root = doc.RootElement()) walk(root);
  return profiles;
}

}  // namespace pliant::deployment

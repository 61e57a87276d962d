#pragma once
// Run-time registry of every IDL type linked into a program, by fully qualified name.
// Used by tools that handle types they do not know at compile time (topic echo, check).

#include <fastdds/dds/topic/TypeSupport.hpp>

#include <algorithm>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace pliant::idl {

class TypeRegistry {
 public:
  using Factory = std::function<eprosima::fastdds::dds::TypeSupport()>;

  static TypeRegistry& instance() {
    static TypeRegistry registry;
    return registry;
  }

  void add_types(std::initializer_list<std::pair<const char*, Factory>> types) {
    for (const auto& [name, factory] : types) factories_[name] = factory;
  }
  void add_type_objects(std::function<void()> registrar) { registrars_.push_back(std::move(registrar)); }

  /// Registers every known type object with the XTypes TypeObjectFactory (idempotent).
  void register_all_type_objects() const {
    for (const auto& r : registrars_) r();
  }
  bool contains(const std::string& name) const { return factories_.count(name) != 0; }
  /// A fresh type support for `name`; throws std::out_of_range for an unknown type.
  eprosima::fastdds::dds::TypeSupport create(const std::string& name) const { return factories_.at(name)(); }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& kv : factories_) out.push_back(kv.first);
    return out;
  }

 private:
  std::map<std::string, Factory> factories_;
  std::vector<std::function<void()>> registrars_;
};

// Each generated IDL library defines link_<lib>(); calling it keeps the library's
// self-registration from being dropped by the static linker.
void link_pliant_idl();

}  // namespace pliant::idl

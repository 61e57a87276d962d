#pragma once
// Compile-time map from an IDL struct to its Fast DDS type support.
// Specialisations are generated from idl/*.idl by cmake/pliant.cmake
// (see build/idl/<lib>/pliant/idl/<lib>_traits.hpp).

namespace pliant::idl {

/// TypeTraits<T>::PubSubType is the fastddsgen TopicDataType of T,
/// TypeTraits<T>::name its fully qualified IDL name ("pliant::common::Header"), and
/// TypeTraits<T>::register_type_objects() registers its XTypes type object
/// so that type-aware tools can decode T.
template <class T>
struct TypeTraits;

}  // namespace pliant::idl

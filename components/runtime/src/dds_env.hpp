#pragma once
// Process environment read by the runtime's DDS layer (dds.cpp). Private to the runtime: the
// component runner and pliant_container read the same variables through these functions.

#include <cstdint>
#include <optional>

namespace pliant::runtime {

/// $PLIANT_SHM_SEGMENT_SIZE, parsed by parse_shm_segment_size (dds.hpp): nullopt when unset or
/// empty, 0 for "profile" (the profile's segment), else the size in bytes. Throws DdsError
/// naming the variable and its value for anything else.
std::optional<std::uint32_t> shm_segment_size_from_env();

}  // namespace pliant::runtime

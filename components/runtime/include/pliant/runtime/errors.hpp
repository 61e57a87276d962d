#pragma once
// Typed exceptions of the runtime. User errors (bad parameters, bad wiring) are thrown as
// these so the lifecycle can report them by name; programming errors stay std::logic_error.

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace pliant::runtime {

/// A parameter value that does not parse or is out of its declared range.
class ParameterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Configuration failed (bad parameter, unknown port remap, DDS entity refused, ...).
class ConfigureError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An activity or lifecycle hook failed while running; the component goes to FAILED.
class ComponentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace pliant::runtime

/// Throws ExceptionType with a fmt-formatted message unless `condition` holds (after Drake's
/// DRAKE_THROW_UNLESS, with a message a user can act on).
#define PLIANT_THROW_UNLESS(condition, ExceptionType, ...)                                    \
  do {                                                                                        \
    if (!(condition)) throw ExceptionType(::fmt::format(__VA_ARGS__));                        \
  } while (false)

#pragma once
// The text of the std::invalid_argument a call throws, for asserting on error messages.

#include <stdexcept>
#include <string>

namespace swarmtune::test {

// The message of the std::invalid_argument thrown by f, or "" if none.
template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace swarmtune::test

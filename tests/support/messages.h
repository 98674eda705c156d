#pragma once
// The text of the std::invalid_argument a call throws, for asserting on error messages.

#include <stdexcept>
#include <string>

namespace swarmtune::test {

// The message of the std::invalid_argument (or the given exception type) thrown by f, or "" if none.
template <class Error = std::invalid_argument, class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace swarmtune::test

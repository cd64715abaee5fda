#pragma once
// Helpers shared by the test binaries of every folder.
#include <functional>
#include <string>

#include "core/error.h"

namespace caslayout {

// The message of the InputError that f throws, or "" when it throws none (other
// exceptions propagate, so a crash is never mistaken for a clear error).
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace caslayout

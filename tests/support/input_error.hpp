#pragma once
// The message of the depal::io::InputError that fn() throws ("" when it throws none), for the
// bad-input tests of every reader.

#include <string>

#include "depal/interfaces/error.hpp"

namespace depal::test {

template <typename Fn>
std::string input_error_of(Fn&& fn) {
  try {
    fn();
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace depal::test

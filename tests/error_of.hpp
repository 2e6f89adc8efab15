#pragma once
// The message of the InputError a call throws, for tests of error messages.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "smctune/where.hpp"

/// The message of the InputError `f` throws ("" and a test failure if it throws none).
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const smctune::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

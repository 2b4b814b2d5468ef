// Exceptions for user-facing errors (pmp exceptions.h style).
//
// Every message says what is wrong, where (file, line, face or vertex index) and, where there is
// one, how to fix it, in a single line: the CLI prints what() as is and exits non-zero. `assert` is
// for programmer errors only.
#pragma once

#include <stdexcept>
#include <string>

namespace texsal {

/// Base of every texsal error that the CLI reports as one line.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file could not be opened, read, written or renamed.
class IOError : public Error {
 public:
  using Error::Error;
};

/// A file or argument was read but its content is wrong (syntax, ranges, counts, non-finite
/// values).
class InvalidInputError : public Error {
 public:
  using Error::Error;
};

/// The mesh is valid but a method cannot handle its topology.
class TopologyError : public Error {
 public:
  using Error::Error;
};

}  // namespace texsal

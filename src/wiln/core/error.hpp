#pragma once
// Error types shared by every module. Bad input is reported by exception at API boundaries (file readers,
// configuration); the registration loop reports failures in its result instead (see registration/icp.hpp).
#include <cstdint>
#include <stdexcept>
#include <string>

namespace wiln {

// Any error caused by input the user gave (a file, a value, a command-line argument).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A malformed, truncated or inconsistent file. The message names the file and where the problem is.
class FileError : public Error {
 public:
  using Error::Error;
  // "FILE: line N: WHAT" (text formats).
  static FileError at_line(const std::string& file, std::uint64_t line, const std::string& what);
  // "FILE: byte offset N: WHAT" (binary formats).
  static FileError at_byte(const std::string& file, std::uint64_t offset, const std::string& what);
  // "FILE: WHAT" (the file as a whole: cannot open, unknown format).
  static FileError whole(const std::string& file, const std::string& what);
};

// A configuration key that is unknown, misspelt, of the wrong type or out of range. Names the key path.
class ConfigError : public Error {
 public:
  using Error::Error;
};

}  // namespace wiln

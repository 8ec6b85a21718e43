#include "wiln/core/error.hpp"

namespace wiln {

FileError FileError::at_line(const std::string& file, std::uint64_t line, const std::string& what) {
  return FileError(file + ": line " + std::to_string(line) + ": " + what);
}
FileError FileError::at_byte(const std::string& file, std::uint64_t offset, const std::string& what) {
  return FileError(file + ": byte offset " + std::to_string(offset) + ": " + what);
}
FileError FileError::whole(const std::string& file, const std::string& what) {
  return FileError(file + ": " + what);
}

}  // namespace wiln

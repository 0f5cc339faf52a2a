// phongrt/error.h — the one exception type of the library. It carries the file it is about and
// a location inside it (a JSON path, an accessor index, an OBJ line), so a user can find the fault.
#pragma once

#include <stdexcept>
#include <string>

namespace phongrt {

/// What went wrong, which decides the CLI's exit code: bad input is 2, failure to write is 1.
enum class ErrorKind { input, output };

class Error : public std::runtime_error {
 public:
  /// `file` may be empty (an option, not a file, is at fault); `location` may be empty too. A multi-line `message`
  /// (a library's report) is kept as its distinct lines joined by "; ", so what() is always one line.
  Error(std::string file, std::string location, std::string message, ErrorKind kind = ErrorKind::input);

  const std::string& file() const { return file_; }
  const std::string& location() const { return location_; }
  const std::string& message() const { return message_; }
  ErrorKind kind() const { return kind_; }

 private:
  std::string file_, location_, message_;
  ErrorKind kind_;
};

}  // namespace phongrt

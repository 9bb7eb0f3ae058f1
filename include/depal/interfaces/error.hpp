#pragma once
// The one error type for bad input files and streams: it names the file, the line (0 when not
// line-oriented) and what is wrong. The CLI prints it and exits with code 2.

#include <stdexcept>
#include <string>

namespace depal::io {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, int line, const std::string& what)
      : std::runtime_error(format(file, line, what)), file_(std::move(file)), line_(line) {}

  const std::string& file() const { return file_; }
  int line() const { return line_; }

 private:
  static std::string format(const std::string& file, int line, const std::string& what) {
    return line > 0 ? file + ":" + std::to_string(line) + ": " + what : file + ": " + what;
  }
  std::string file_;
  int line_;
};

}  // namespace depal::io

// The error every hanim reader throws on malformed input: it names the source and the line.
#pragma once

#include <stdexcept>
#include <string>

namespace hanim {

class FormatError : public std::runtime_error {
 public:
  FormatError(const std::string& source, int line, const std::string& message)
      : std::runtime_error(source + ":" + std::to_string(line) + ": " + message), source_(source), line_(line) {}

  const std::string& source() const { return source_; }
  int line() const { return line_; }  // 1-based; 0 when the error concerns the whole file

 private:
  std::string source_;
  int line_;
};

}  // namespace hanim

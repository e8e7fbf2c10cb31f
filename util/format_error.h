// The error every reader of a project file throws on bad content: it names the source, the line
// and (where there is one) the field, and says what was expected.
#pragma once

#include <stdexcept>
#include <string>

namespace hanimcap::util {

class FormatError : public std::runtime_error {
 public:
  // what() = "<source>:<line>: <field>: <message>", without "<field>: " when the field is empty.
  FormatError(const std::string& source, int line, const std::string& field, const std::string& message);
  FormatError(const std::string& source, int line, const std::string& message)
      : FormatError(source, line, "", message) {}

  const std::string& source() const { return source_; }
  int line() const { return line_; }  // 1-based; 0 when the error concerns the whole file
  const std::string& field() const { return field_; }

 private:
  std::string source_;
  int line_;
  std::string field_;
};

}  // namespace hanimcap::util

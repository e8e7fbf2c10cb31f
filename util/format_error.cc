#include "util/format_error.h"

namespace hanimcap::util {

FormatError::FormatError(const std::string& source, int line, const std::string& field, const std::string& message)
    : std::runtime_error(source + ":" + std::to_string(line) + ": " + (field.empty() ? "" : field + ": ") + message),
      source_(source),
      line_(line),
      field_(field) {}

}  // namespace hanimcap::util

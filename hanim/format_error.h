// The error every hanim reader throws on malformed input: it names the source and the line.
#pragma once

#include "util/format_error.h"

namespace hanimcap::hanim {

using FormatError = util::FormatError;

}  // namespace hanimcap::hanim

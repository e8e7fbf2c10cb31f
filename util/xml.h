// Text inside XML and HTML documents (X3D scenes, SVG plots, the HTML reports).
#pragma once

#include <string>
#include <string_view>

namespace hanimcap::util {

// `s` with & < > ' " replaced by their entities: safe as element text and in either kind of quoted
// attribute value.
std::string EscapeXml(std::string_view s);

}  // namespace hanimcap::util

// Internal: the marker-set part of markers.yaml and subject.yaml, read from an already parsed node
// so that errors keep the lines of the file they came from.
#pragma once

#include <string>

#include "hanim/markers.h"
#include "util/yaml_reader.h"

namespace hanimcap::hanim {

// `node` is the marker-set map (format, version, name, description, tags); `field` its path in
// the document ("" at the top, "markers" inside subject.yaml).
MarkerSet MarkerSetFromYaml(const YAML::Node& node, const util::YamlReader& r, const std::string& field);

}  // namespace hanimcap::hanim

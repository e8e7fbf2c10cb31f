// Reading and writing the project's YAML files (rig.yaml, markers.yaml, subject.yaml, board.yaml)
// with errors that name the file, the field and the line, and numbers that round-trip exactly.
#pragma once

#include <initializer_list>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>

#include "util/format_error.h"

namespace hanimcap::util {

// Parses YAML text; malformed YAML throws FormatError with yaml-cpp's line.
YAML::Node LoadYaml(const std::string& text, const std::string& source);

// 1-based line of a node (0 when yaml-cpp has none).
int LineOf(const YAML::Node& node);
// "'abc'", "a list of 3", "a map", "nothing": what a wrong node was, for messages.
std::string Describe(const YAML::Node& node);

// Typed access to a parsed document. Every failure throws FormatError naming the source, the
// dotted field path ("cameras[2].intrinsics") and the line, and saying what was expected.
class YamlReader {
 public:
  explicit YamlReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& field, const std::string& message) const;

  // The document must be a map with `format: <name>` and `version: <version>`.
  void ExpectFormat(const YAML::Node& root, const char* name, int version) const;
  // Unknown keys are errors, and so are repeated ones (yaml-cpp would silently keep one).
  void CheckKeys(const YAML::Node& map, const std::string& field, std::initializer_list<const char*> allowed) const;
  YAML::Node Required(const YAML::Node& map, const std::string& parent, const char* key,
                      const std::string& expected) const;

  std::string String(const YAML::Node& node, const std::string& field) const;
  // Exact (std::from_chars, independent of the locale) and finite.
  double Number(const YAML::Node& node, const std::string& field) const;
  double Positive(const YAML::Node& node, const std::string& field) const;
  double NonNegative(const YAML::Node& node, const std::string& field) const;
  int Integer(const YAML::Node& node, const std::string& field) const;
  // A list of exactly `count` numbers; `names` describes them, e.g. "[fx, fy, cx, cy]".
  std::vector<double> Numbers(const YAML::Node& node, const std::string& field, size_t count, const char* names,
                              bool non_negative = false) const;
  Eigen::Vector3d Vector3(const YAML::Node& node, const std::string& field) const;
  // A non-empty list.
  YAML::Node List(const YAML::Node& node, const std::string& field, const std::string& what) const;

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

std::string Field(const std::string& parent, const std::string& key);  // "a.b", or "b" at the top
std::string Index(const std::string& field, size_t i);                 // "a[3]"

// The shortest text that reads back to the same double ("900", "0.0004", "0.7071067811865476"):
// fixed where short, scientific otherwise, always with a '.' in the mantissa ("1.0e-20") so that
// YAML 1.1 readers (PyYAML) see a float.
std::string FormatNumber(double value);
std::string FormatNumbers(const double* values, size_t count);  // "[1, 2.5, 3]"
std::string FormatVector(const Eigen::Vector3d& v);
// A YAML double-quoted scalar, safe for any text.
std::string QuoteYaml(const std::string& text);

}  // namespace hanimcap::util

#include "util/yaml_reader.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>

namespace hanimcap::util {

YAML::Node LoadYaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw FormatError(source, e.mark.is_null() ? 0 : e.mark.line + 1, "malformed YAML: " + e.msg);
  }
}

int LineOf(const YAML::Node& node) { return node.Mark().is_null() ? 0 : node.Mark().line + 1; }

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list of " + std::to_string(node.size());
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

std::string Field(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string Index(const std::string& field, size_t i) { return field + "[" + std::to_string(i) + "]"; }

void YamlReader::Fail(const YAML::Node& node, const std::string& field, const std::string& message) const {
  throw FormatError(source_, LineOf(node), field, message);
}

void YamlReader::ExpectFormat(const YAML::Node& root, const char* name, int version) const {
  const std::string expected_root = "expected a map starting with 'format: " + std::string(name) + "'";
  if (root.IsNull()) Fail(root, "", "the file is empty; " + expected_root);
  if (!root.IsMap()) Fail(root, "", expected_root + ", got " + Describe(root));
  const std::string format = String(Required(root, "", "format", name), "format");
  if (format != name) Fail(root["format"], "format", "expected '" + std::string(name) + "', got '" + format + "'");
  const YAML::Node version_node = Required(root, "", "version", std::to_string(version));
  const int v = Integer(version_node, "version");
  if (v != version)
    Fail(version_node, "version", std::to_string(v) + " is not supported; expected " + std::to_string(version));
}

void YamlReader::CheckKeys(const YAML::Node& map, const std::string& field,
                           std::initializer_list<const char*> allowed) const {
  std::string allowed_list;
  for (const char* key : allowed) allowed_list += std::string(allowed_list.empty() ? "" : ", ") + key;
  std::map<std::string, int> seen;
  for (const auto& entry : map) {
    const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "";
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known)
      Fail(entry.first, Field(field, key),
           "unknown key " + Describe(entry.first) + "; expected one of " + allowed_list);
    if (!seen.emplace(key, LineOf(entry.first)).second) {
      Fail(entry.first, Field(field, key), "repeated key (first on line " + std::to_string(seen[key]) + ")");
    }
  }
}

YAML::Node YamlReader::Required(const YAML::Node& map, const std::string& parent, const char* key,
                                const std::string& expected) const {
  const YAML::Node node = map[key];
  if (!node.IsDefined()) Fail(map, Field(parent, key), "missing; expected " + expected);
  return node;
}

std::string YamlReader::String(const YAML::Node& node, const std::string& field) const {
  if (!node.IsScalar()) Fail(node, field, "expected a string, got " + Describe(node));
  return node.Scalar();
}

double YamlReader::Number(const YAML::Node& node, const std::string& field) const {
  if (!node.IsScalar()) Fail(node, field, "expected a number, got " + Describe(node));
  const std::string& text = node.Scalar();
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;
  double value = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end || begin == end || !std::isfinite(value)) {
    Fail(node, field, "expected a finite number, got " + Describe(node));
  }
  return value;
}

double YamlReader::Positive(const YAML::Node& node, const std::string& field) const {
  const double value = Number(node, field);
  if (!(value > 0)) Fail(node, field, "expected a positive number, got " + Describe(node));
  return value;
}

double YamlReader::NonNegative(const YAML::Node& node, const std::string& field) const {
  const double value = Number(node, field);
  if (!(value >= 0)) Fail(node, field, "expected a number >= 0, got " + Describe(node));
  return value;
}

int YamlReader::Integer(const YAML::Node& node, const std::string& field) const {
  if (!node.IsScalar()) Fail(node, field, "expected an integer, got " + Describe(node));
  const std::string& text = node.Scalar();
  int value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size() || text.empty()) {
    Fail(node, field, "expected an integer, got " + Describe(node));
  }
  return value;
}

std::vector<double> YamlReader::Numbers(const YAML::Node& node, const std::string& field, size_t count,
                                        const char* names, bool non_negative) const {
  const std::string expected = "expected a list of " + std::to_string(count) + " numbers " + names;
  if (!node.IsSequence()) Fail(node, field, expected + ", got " + Describe(node));
  if (node.size() != count) Fail(node, field, expected + ", got a list of " + std::to_string(node.size()));
  std::vector<double> values;
  for (size_t i = 0; i < count; ++i) {
    values.push_back(non_negative ? NonNegative(node[i], Index(field, i)) : Number(node[i], Index(field, i)));
  }
  return values;
}

Eigen::Vector3d YamlReader::Vector3(const YAML::Node& node, const std::string& field) const {
  const std::vector<double> v = Numbers(node, field, 3, "[x, y, z]");
  return {v[0], v[1], v[2]};
}

YAML::Node YamlReader::List(const YAML::Node& node, const std::string& field, const std::string& what) const {
  if (!node.IsSequence() || node.size() == 0)
    Fail(node, field, "expected a list of at least one " + what + ", got " + Describe(node));
  return node;
}

std::string FormatNumber(double value) {
  const double magnitude = std::abs(value);
  const bool fixed = value == 0 || (magnitude >= 1e-5 && magnitude < 1e15);
  char text[64];
  const auto result =
      std::to_chars(text, text + sizeof(text), value, fixed ? std::chars_format::fixed : std::chars_format::scientific);
  std::string out(text, result.ptr);
  const size_t exponent = out.find('e');
  if (!fixed && exponent != std::string::npos && out.find('.') == std::string::npos) out.insert(exponent, ".0");
  return out;
}

std::string FormatNumbers(const double* values, size_t count) {
  std::string text = "[";
  for (size_t i = 0; i < count; ++i) text += (i ? ", " : "") + FormatNumber(values[i]);
  return text + "]";
}

std::string FormatVector(const Eigen::Vector3d& v) { return FormatNumbers(v.data(), 3); }

std::string QuoteYaml(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || c == 0x7f) {
      char escape[8];
      std::snprintf(escape, sizeof(escape), "\\x%02x", c);
      out += escape;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

}  // namespace hanimcap::util

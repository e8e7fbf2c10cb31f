#include "hanim/subject.h"

#include <sstream>
#include <stdexcept>

#include "hanim/markers_yaml.h"
#include "util/text_file.h"

namespace hanimcap::hanim {

Body MakeBody(const Subject& subject) {
  Skeleton skeleton = Skeleton::Build(subject.loa, subject.table);
  std::vector<double> scales(skeleton.num_joints(), 1.0);
  for (const auto& [segment, scale] : subject.segment_scales) {
    int joint = -1;
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      if (skeleton.joints()[j].segment == segment || skeleton.joints()[j].segment2 == segment) joint = j;
    }
    if (joint < 0) {
      throw std::invalid_argument("subject " + subject.name + ": no segment '" + segment + "' at LOA " +
                                  std::to_string(subject.loa));
    }
    scales[joint] = scale;
  }
  return Body(std::move(skeleton), std::move(scales));
}

Subject ParseSubject(const std::string& yaml, const std::string& source_name) {
  const YAML::Node root = util::LoadYaml(yaml, source_name);
  const util::YamlReader r(source_name);
  r.ExpectFormat(root, "hanimcap-subject", 1);
  r.CheckKeys(root, "", {"format", "version", "name", "loa", "table", "segment_scales", "markers"});
  Subject s;
  if (const YAML::Node n = root["name"]) s.name = r.String(n, "name");
  if (const YAML::Node n = root["loa"]) {
    s.loa = r.Integer(n, "loa");
    if (s.loa < 0 || s.loa > 3) r.Fail(n, "loa", "expected an H-Anim LOA: 0, 1, 2 or 3");
  }
  if (const YAML::Node n = root["table"]) {
    if (!ParseTable(r.String(n, "table"), &s.table)) r.Fail(n, "table", "expected 'corrected' or 'annex'");
  }
  const Skeleton skeleton = Skeleton::Build(s.loa, s.table);
  if (const YAML::Node scales = root["segment_scales"]) {
    if (!scales.IsMap())
      r.Fail(scales, "segment_scales", "expected a map of segment name: scale, got " + util::Describe(scales));
    for (const auto& entry : scales) {
      const std::string segment = r.String(entry.first, "segment_scales");
      const std::string field = util::Field("segment_scales", segment);
      bool known = false;
      for (const Joint& j : skeleton.joints()) known = known || j.segment == segment;
      if (!known)
        r.Fail(entry.first, field,
               "no such segment at LOA " + std::to_string(s.loa) + " (use H-Anim 1.1 segment names)");
      if (!s.segment_scales.emplace(segment, r.Positive(entry.second, field)).second)
        r.Fail(entry.first, field, "repeated segment");
    }
  }
  // The tags as mounted are a marker set of their own, embedded.
  if (const YAML::Node markers = root["markers"]) s.markers = MarkerSetFromYaml(markers, r, "markers");
  return s;
}

Subject ReadSubject(const std::string& path) { return ParseSubject(util::ReadTextFile(path), path); }

std::string SubjectToYaml(const Subject& s) {
  std::ostringstream out;
  out << "# hanimcap subject: one person's segment scales (1 = the H-Anim default body) and the tags as\n"
         "# mounted on them (humanoid rest coordinates of the default body, metres).\n";
  out << "format: hanimcap-subject\nversion: 1\n";
  out << "name: " << util::QuoteYaml(s.name) << "\n";
  out << "loa: " << s.loa << "\ntable: " << TableName(s.table) << "\n";
  out << "segment_scales:" << (s.segment_scales.empty() ? " {}" : "") << "\n";
  for (const auto& [segment, scale] : s.segment_scales)
    out << "  " << segment << ": " << util::FormatNumber(scale) << "\n";
  if (!s.markers.tags.empty()) {
    out << "markers:\n";
    // The marker set's own text, indented under the key (its format/version lines are allowed there).
    std::istringstream markers(MarkerSetToYaml(s.markers));
    std::string line;
    while (std::getline(markers, line)) {
      if (!line.empty() && line[0] != '#') out << "  " << line << "\n";
    }
  }
  return out.str();
}

void WriteSubject(const Subject& subject, const std::string& path) {
  util::WriteTextFileAtomically(path, SubjectToYaml(subject));
}

}  // namespace hanimcap::hanim

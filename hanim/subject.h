// A subject: one person's proportions (per-segment scales) and where their tags really are. The
// file is subject.yaml; subject calibration writes it and synthetic sessions store the true one.
#pragma once

#include <map>
#include <string>

#include "hanim/body.h"
#include "hanim/markers.h"

namespace hanimcap::hanim {

struct Subject {
  std::string name;
  int loa = 1;
  Table table = Table::kCorrected;
  std::map<std::string, double> segment_scales;  // by H-Anim 1.1 segment name; absent = 1
  MarkerSet markers;                             // the tags as mounted on this subject

  bool operator==(const Subject&) const = default;
};

// The subject's body: the LOA skeleton with its segment scales. Throws std::invalid_argument
// for a segment the skeleton lacks or a bad scale.
Body MakeBody(const Subject& subject);

// subject.yaml. Errors name the file, the field and the line.
Subject ReadSubject(const std::string& path);
Subject ParseSubject(const std::string& yaml, const std::string& source_name = "<subject>");
std::string SubjectToYaml(const Subject& subject);
void WriteSubject(const Subject& subject, const std::string& path);

}  // namespace hanimcap::hanim

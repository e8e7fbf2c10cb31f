#include "capture/apriltag_family.h"

#include <map>
#include <stdexcept>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>
}

namespace hanimcap::capture {
namespace {

struct FamilyFunctions {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
  bool detectable;
};

constexpr FamilyFunctions kFamilies[] = {
    {"tag16h5", tag16h5_create, tag16h5_destroy, false},
    {"tag25h9", tag25h9_create, tag25h9_destroy, false},
    {"tag36h10", tag36h10_create, tag36h10_destroy, false},
    {"tag36h11", tag36h11_create, tag36h11_destroy, true},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy, true},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy, false},
};

const FamilyFunctions* Find(const std::string& name) {
  for (const FamilyFunctions& f : kFamilies) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

std::string JoinNames(bool detectable_only) {
  std::string names;
  for (const FamilyFunctions& f : kFamilies) {
    if (!detectable_only || f.detectable) names += std::string(names.empty() ? "" : ", ") + f.name;
  }
  return names;
}

}  // namespace

bool IsApriltagFamily(const std::string& name) { return Find(name) != nullptr; }

const std::string& ApriltagFamilyNames() {
  static const std::string names = JoinNames(false);
  return names;
}

bool IsDetectableFamily(const std::string& name) {
  const FamilyFunctions* f = Find(name);
  return f != nullptr && f->detectable;
}

const std::string& DetectableFamilyNames() {
  static const std::string names = JoinNames(true);
  return names;
}

ApriltagFamilyPtr CreateApriltagFamily(const std::string& name) {
  const FamilyFunctions* f = Find(name);
  if (f == nullptr) return ApriltagFamilyPtr(nullptr, [](apriltag_family_t*) {});
  return ApriltagFamilyPtr(f->create(), f->destroy);
}

const apriltag_family& SharedApriltagFamily(const std::string& name) {
  // All of them at once, on first use: creating one copies its code table, at most 0.4 MB.
  static const std::map<std::string, ApriltagFamilyPtr> shared = [] {
    std::map<std::string, ApriltagFamilyPtr> all;
    for (const FamilyFunctions& f : kFamilies) all.emplace(f.name, ApriltagFamilyPtr(f.create(), f.destroy));
    return all;
  }();
  const auto it = shared.find(name);
  if (it == shared.end()) {
    throw std::invalid_argument("unknown tag family '" + name + "' (apriltag 3.3 has " + ApriltagFamilyNames() + ")");
  }
  return *it->second;
}

}  // namespace hanimcap::capture

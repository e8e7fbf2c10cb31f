#include "capture/clock_alignment.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace capture {

void ClockAlignment::Add(int camera, const Frame& frame) {
  if (camera < 0 || camera >= static_cast<int>(host_minus_device_.size()))
    throw std::out_of_range("ClockAlignment: camera " + std::to_string(camera) + " of " +
                            std::to_string(host_minus_device_.size()));
  if (frame.host_t_ns != 0) host_minus_device_[camera].push_back(frame.host_t_ns - frame.t_ns);
}

std::vector<int64_t> ClockAlignment::Shifts() const {
  std::vector<int64_t> shifts;
  for (std::vector<int64_t> v : host_minus_device_) {
    if (v.empty()) {
      shifts.push_back(0);
      continue;
    }
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    shifts.push_back(v[v.size() / 2]);
  }
  return shifts;
}

}  // namespace capture

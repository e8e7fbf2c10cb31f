#include "capture/clock_alignment.h"

#include <stdexcept>
#include <string>

namespace hanimcap::capture {

void ClockAlignment::Add(int camera, const Frame& frame) {
  if (camera < 0 || camera >= static_cast<int>(medians_.size()))
    throw std::out_of_range("ClockAlignment: camera " + std::to_string(camera) + " of " +
                            std::to_string(medians_.size()));
  if (frame.host_t_ns == 0) return;
  RunningMedian& m = medians_[camera];
  const int64_t v = frame.host_t_ns - frame.t_ns;
  if (!m.upper.empty() && v < m.upper.top())
    m.lower.push(v);
  else
    m.upper.push(v);
  // Rebalance to |lower| = floor(n / 2): upper.top() is then element n / 2 of the sorted values.
  if (m.lower.size() > m.upper.size()) {
    m.upper.push(m.lower.top());
    m.lower.pop();
  } else if (m.upper.size() > m.lower.size() + 1) {
    m.lower.push(m.upper.top());
    m.upper.pop();
  }
}

int64_t ClockAlignment::Shift(int camera) const {
  const RunningMedian& m = medians_.at(camera);
  return m.upper.empty() ? 0 : m.upper.top();
}

std::vector<int64_t> ClockAlignment::Shifts() const {
  std::vector<int64_t> shifts;
  for (size_t c = 0; c < medians_.size(); ++c) shifts.push_back(Shift(static_cast<int>(c)));
  return shifts;
}

}  // namespace hanimcap::capture

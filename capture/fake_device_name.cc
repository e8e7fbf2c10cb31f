#include "capture/fake_device_name.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <set>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "capture/fake_frame_content.h"

namespace hanimcap::capture {

bool IsFakeDeviceName(const std::string& device) { return device.rfind("fake:", 0) == 0; }

namespace {

constexpr char kFakeKeys[] =
    "clock=real|sim, drop=S1:S2:..., error=..., truncate=..., unplug_at=N, busy, no_bandwidth, "
    "slow_consumer_ms=X, drift_ppm=X, jitter_us=X, offset_ms=X, latency_ms=X, seed=N";

template <typename T>
std::optional<T> ParseNumber(const std::string& text) {
  T value{};
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end) return std::nullopt;
  if constexpr (std::is_floating_point_v<T>)
    if (!std::isfinite(value)) return std::nullopt;
  return value;
}

std::invalid_argument BadValue(const std::string& device, const std::string& key, const std::string& value,
                               const char* expected) {
  return std::invalid_argument("fake device '" + device + "': " + key + "=" + value + " is not " + expected);
}

double ParseDouble(const std::string& device, const std::string& key, const std::string& value) {
  if (auto v = ParseNumber<double>(value)) return *v;
  throw BadValue(device, key, value, "a number");
}

template <typename T>
T ParseInteger(const std::string& device, const std::string& key, const std::string& value) {
  if (auto v = ParseNumber<T>(value)) return *v;
  throw BadValue(device, key, value, "a non-negative integer");
}

std::set<uint64_t> ParseSequenceList(const std::string& device, const std::string& key, const std::string& value) {
  std::set<uint64_t> seqs;
  for (size_t begin = 0;;) {
    const size_t colon = value.find(':', begin);
    const auto seq = ParseNumber<uint64_t>(value.substr(begin, colon - begin));
    if (!seq) throw BadValue(device, key, value, "a list of sequence numbers (e.g. 3:17:40)");
    seqs.insert(*seq);
    if (colon == std::string::npos) return seqs;
    begin = colon + 1;
  }
}

int64_t Nanoseconds(double value, double unit_ns) { return std::llround(value * unit_ns); }

// The comma-separated parts after "fake:": the source, then the options.
std::vector<std::string> SplitParts(const std::string& device) {
  std::vector<std::string> parts;
  for (size_t begin = 5;;) {
    const size_t comma = device.find(',', begin);
    parts.push_back(device.substr(begin, comma - begin));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return parts;
}

// What the options ask of the fake.
struct FakeOptions {
  FakeFaults faults;
  FakeTiming timing;
  bool simulated = false;
};

// One option part (key=value, or a flag) into *options; throws naming the part and the keys.
void ParseOption(const std::string& device, const std::string& part, FakeOptions* options) {
  FakeFaults& faults = options->faults;
  FakeTiming& timing = options->timing;
  const size_t eq = part.find('=');
  const std::string key = part.substr(0, eq);
  const bool has_value = eq != std::string::npos;
  const std::string value = has_value ? part.substr(eq + 1) : std::string();
  const bool flag = key == "busy" || key == "no_bandwidth";
  if (flag ? has_value : !has_value)
    throw std::invalid_argument("fake device '" + device + "': '" + part + "': " +
                                (flag ? key + " takes no value" : "expected key=value") + " (keys: " + kFakeKeys + ")");
  if (key == "clock") {
    if (value != "real" && value != "sim")
      throw std::invalid_argument("fake device '" + device + "': clock=" + value +
                                  ": expected clock=real or clock=sim");
    options->simulated = value == "sim";
  } else if (key == "drop") {
    faults.drop = ParseSequenceList(device, key, value);
  } else if (key == "error") {
    faults.error = ParseSequenceList(device, key, value);
  } else if (key == "truncate") {
    faults.truncate = ParseSequenceList(device, key, value);
  } else if (key == "unplug_at") {
    faults.unplug_at = static_cast<int64_t>(ParseInteger<uint32_t>(device, key, value));
  } else if (key == "busy") {
    faults.busy = true;
  } else if (key == "no_bandwidth") {
    faults.no_bandwidth = true;
  } else if (key == "slow_consumer_ms") {
    faults.slow_consumer_ns = Nanoseconds(ParseDouble(device, key, value), 1e6);
  } else if (key == "drift_ppm") {
    timing.drift_ppm = ParseDouble(device, key, value);
  } else if (key == "jitter_us") {
    timing.timestamp_jitter_ns = Nanoseconds(ParseDouble(device, key, value), 1e3);
  } else if (key == "offset_ms") {
    timing.timestamp_offset_ns = Nanoseconds(ParseDouble(device, key, value), 1e6);
  } else if (key == "latency_ms") {
    timing.latency_ns = Nanoseconds(ParseDouble(device, key, value), 1e6);
  } else if (key == "seed") {
    timing.seed = ParseInteger<uint64_t>(device, key, value);
  } else {
    throw std::invalid_argument("fake device '" + device + "': unknown key '" + key + "' (keys: " + kFakeKeys + ")");
  }
}

// Every option part (parts[1] on), then the durations that cannot be negative.
FakeOptions ParseOptions(const std::string& device, const std::vector<std::string>& parts) {
  FakeOptions options;
  for (size_t i = 1; i < parts.size(); ++i) ParseOption(device, parts[i], &options);
  if (options.faults.slow_consumer_ns < 0 || options.timing.timestamp_jitter_ns < 0 || options.timing.latency_ns < 0)
    throw std::invalid_argument("fake device '" + device +
                                "': slow_consumer_ms, jitter_us and latency_ms cannot be negative");
  return options;
}

// The camera the source part names: the test pattern, or a camera of a recorded session.
FakeDeviceSpec SpecForSource(const std::string& device, const std::string& source) {
  FakeDeviceSpec spec;
  const size_t at = source.rfind('@');
  if (source == "pattern") {
    spec.config = DefaultFakeConfig();
  } else if (at != std::string::npos && at > 0 && at + 1 < source.size()) {
    spec.config = FakeConfigFromSession(source.substr(0, at), source.substr(at + 1));
    spec.plays_recording = true;
  } else {
    throw std::invalid_argument("fake device '" + device + "': '" + source +
                                "' is neither 'pattern' nor SESSION@CAMERA (e.g. fake:pattern,clock=sim or "
                                "fake:recordings/walk3@cam0)");
  }
  return spec;
}

}  // namespace

FakeDeviceSpec ParseFakeDeviceName(const std::string& device) {
  if (!IsFakeDeviceName(device))
    throw std::invalid_argument("'" + device + "' is not a fake device name (fake:pattern or fake:SESSION@CAMERA)");
  const std::vector<std::string> parts = SplitParts(device);
  // The options first, so that a typo is reported before a session is loaded.
  const FakeOptions options = ParseOptions(device, parts);
  FakeDeviceSpec spec = SpecForSource(device, parts[0]);
  spec.config.path = device;
  spec.config.faults = options.faults;
  spec.config.timing = options.timing;
  spec.simulated_clock = options.simulated;
  return spec;
}

}  // namespace hanimcap::capture

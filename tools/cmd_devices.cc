// hanimcap devices [DEV...]: the cameras there are, with their formats, sizes, rates and controls.
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pipeline/capture_devices.h"
#include "tools/commands.h"

namespace hanimcap::cli {
namespace {

struct Args {
  std::vector<std::string> devices;
  bool json = false;
};

nlohmann::json ToJson(const capture::DeviceDescription& d) {
  nlohmann::json formats = nlohmann::json::array();
  for (const capture::DeviceFormat& f : d.formats) {
    nlohmann::json sizes = nlohmann::json::array();
    for (const capture::DeviceFrameSize& s : f.sizes)
      sizes.push_back({{"width", s.width}, {"height", s.height}, {"fps", s.fps}});
    formats.push_back({{"fourcc", f.fourcc}, {"description", f.description}, {"sizes", sizes}});
  }
  nlohmann::json controls = nlohmann::json::array();
  for (const capture::DeviceControl& c : d.controls) {
    nlohmann::json j = {{"name", c.name},   {"type", c.type}, {"min", c.minimum},
                        {"max", c.maximum}, {"step", c.step}, {"default", c.default_value},
                        {"value", c.value}};
    for (auto& [v, name] : c.menu) j["menu"][std::to_string(v)] = name;
    controls.push_back(j);
  }
  return {{"device", d.path},     {"card", d.card},     {"driver", d.driver},  {"bus_info", d.bus_info},
          {"capture", d.capture}, {"formats", formats}, {"controls", controls}};
}

void Print(const capture::DeviceDescription& d) {
  std::printf("%s: %s (%s, %s)%s\n", d.path.c_str(), d.card.c_str(), d.driver.c_str(), d.bus_info.c_str(),
              d.capture ? "" : " - not a capture node (UVC metadata or output)");
  for (const capture::DeviceFormat& f : d.formats) {
    std::printf("  %s (%s)\n", f.fourcc.c_str(), f.description.c_str());
    for (const capture::DeviceFrameSize& s : f.sizes) {
      std::string rates;
      for (double r : s.fps) rates += (rates.empty() ? "" : ", ") + fmt::format("{:.4g}", r);
      std::printf("    %dx%d at %s fps\n", s.width, s.height, rates.c_str());
    }
  }
  if (!d.controls.empty()) std::printf("  controls:\n");
  for (const capture::DeviceControl& c : d.controls) {
    std::string menu;
    for (auto& [v, name] : c.menu) menu += fmt::format("{}{}={}", menu.empty() ? " [" : ", ", v, name);
    if (!menu.empty()) menu += "]";
    std::printf("    %-34s %-4s %d..%d step %d, default %d, now %d%s\n", c.name.c_str(), c.type.c_str(), c.minimum,
                c.maximum, c.step, c.default_value, c.value, menu.c_str());
  }
}

void Run(const Args& args) {
  std::vector<std::string> devices = args.devices.empty() ? capture::ListVideoDevices() : args.devices;
  if (devices.empty()) {
    std::fprintf(stderr,
                 "no cameras: /dev has no video devices. Plug a webcam in (dmesg shows whether the uvcvideo "
                 "driver took it), or try a fake one: hanimcap devices fake:pattern\n");
    if (args.json) std::printf("[]\n");
    return;
  }
  nlohmann::json all = nlohmann::json::array();
  int failed = 0;
  for (const std::string& device : devices) {
    try {
      const capture::DeviceDescription d = pipeline::DescribeCaptureDevice(device);
      if (args.json)
        all.push_back(ToJson(d));
      else
        Print(d);
    } catch (const std::exception& e) {
      ++failed;
      std::fprintf(stderr, "%s\n", e.what());
    }
  }
  if (args.json) std::printf("%s\n", all.dump(2).c_str());
  if (!args.devices.empty() && failed > 0)
    throw std::runtime_error(std::to_string(failed) + " of the devices named could not be queried (see above)");
}

}  // namespace

void AddDevicesCommand(CLI::App& app) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("devices", "List cameras with their formats, sizes, rates and controls");
  cmd->add_option("devices", args->devices, "Devices to describe (default: every /dev/video*); fake:... for fakes");
  cmd->add_flag("--json", args->json, "JSON on stdout");
  cmd->callback([args] { Run(*args); });
}

}  // namespace hanimcap::cli

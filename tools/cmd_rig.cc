// hanimcap rig convert IN --out OUT.yaml [--format hanimcap|kalibr|opencv]: a rig file in another
// tool's format (calib/rig_formats.h); the input's format is recognised by its content.
#include <cstdio>
#include <memory>
#include <string>

#include "calib/rig_formats.h"
#include "tools/commands.h"
#include "util/text_file.h"

namespace hanimcap::cli {

void AddRigCommand(CLI::App& app) {
  struct Args {
    std::string in;
    std::string out;
    std::string format = "hanimcap";
  };
  auto args = std::make_shared<Args>();
  CLI::App* rig = app.add_subcommand("rig", "Rig files: convert between hanimcap, Kalibr and OpenCV");
  rig->require_subcommand(1);
  CLI::App* convert = rig->add_subcommand(
      "convert",
      "Convert a rig (hanimcap rig.yaml, Kalibr camchain.yaml or OpenCV FileStorage YAML, recognised by content)");
  convert->add_option("IN", args->in, "Input rig file")->required();
  convert->add_option("--out", args->out, "Output rig file (.yaml or .yml)")->required();
  convert->add_option("--format", args->format, "Output format")
      ->check(CLI::IsMember({"hanimcap", "kalibr", "opencv"}))
      ->capture_default_str();
  convert->callback([args] {
    const std::string ext = util::Extension(args->out);
    if (ext != "yaml" && ext != "yml") throw UsageError("--out " + args->out + ": use .yaml or .yml");
    calib::RigFormat in_format, out_format;
    calib::ParseRigFormat(args->format, &out_format);
    const calib::Rig rig = calib::ImportRig(args->in, &in_format);
    calib::WriteRigAs(rig, out_format, args->out);
    std::printf("%s (%s, %zu camera%s) -> %s (%s)\n", args->in.c_str(), calib::RigFormatName(in_format),
                rig.cameras.size(), rig.cameras.size() == 1 ? "" : "s", args->out.c_str(),
                calib::RigFormatName(out_format));
  });
}

}  // namespace hanimcap::cli

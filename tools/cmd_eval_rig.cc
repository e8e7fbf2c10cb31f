// hanimcap eval-rig TRUE_RIG.yaml RIG.yaml [--align]: how far a calibrated rig is from the true one
// (calib/rig_eval.h), one JSON line per camera and a summary line with the worst camera's figures
// and the floor's.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "calib/rig_eval.h"
#include "tools/commands.h"

namespace hanimcap::cli {

void AddEvalRigCommand(CLI::App& app) {
  struct Args {
    std::string truth;
    std::string estimate;
    bool align = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("eval-rig", "Compare a calibrated rig with the true one (JSON lines per camera)");
  cmd->add_option("TRUE_RIG", args->truth, "The true rig (rig.yaml)")->required();
  cmd->add_option("RIG", args->estimate, "The calibrated rig (rig.yaml)")->required();
  cmd->add_flag("--align", args->align,
                "First move RIG onto TRUE_RIG by the rigid transform that best fits the camera centres (for rigs "
                "in different world frames; needs 3 cameras not on a line). The floor's tilt and heading are always "
                "taken without it");
  cmd->callback([args] {
    const calib::Rig truth = calib::ReadRig(args->truth);
    const calib::Rig estimate = calib::ReadRig(args->estimate);
    const calib::RigEvaluation eval =
        calib::EvaluateRig(truth, estimate, args->align ? calib::RigAlignment::kRigid : calib::RigAlignment::kNone);
    nlohmann::ordered_json summary = {{"summary", "eval-rig"},
                                      {"cameras", eval.cameras.size()},
                                      {"aligned", args->align},
                                      {"max_focal_rel_err", 0.0},
                                      {"max_principal_point_err_px", 0.0},
                                      {"max_position_err_mm", 0.0},
                                      {"max_rotation_err_deg", 0.0},
                                      {"max_projection_err_px", 0.0},
                                      {"floor_tilt_deg", eval.floor_tilt_deg},
                                      {"heading_err_deg", eval.heading_err_deg}};
    auto keep_max = [&summary](const char* key, double value) {
      summary[key] = std::max(summary[key].get<double>(), value);
    };
    for (const calib::CameraError& e : eval.cameras) {
      const nlohmann::ordered_json line = {{"camera", e.camera},
                                           {"focal_rel_err", e.focal_rel_err},
                                           {"principal_point_err_px", e.principal_point_err_px},
                                           {"position_err_mm", e.position_err_mm},
                                           {"rotation_err_deg", e.rotation_err_deg},
                                           {"projection_err_px", e.projection_err_px},
                                           {"projection_rms_px", e.projection_rms_px}};
      std::printf("%s\n", line.dump().c_str());
      keep_max("max_focal_rel_err", e.focal_rel_err);
      keep_max("max_principal_point_err_px", e.principal_point_err_px);
      keep_max("max_position_err_mm", e.position_err_mm);
      keep_max("max_rotation_err_deg", e.rotation_err_deg);
      keep_max("max_projection_err_px", e.projection_err_px);
    }
    std::printf("%s\n", summary.dump().c_str());
  });
}

}  // namespace hanimcap::cli

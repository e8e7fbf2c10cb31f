// hanimcap eval SESSION MOTION.json [--subject S.yaml]: how far a solved motion is from a rendered
// session's truth (solve/metrics.h), as one JSON object.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "hanim/motion_json.h"
#include "hanim/subject.h"
#include "solve/metrics.h"
#include "tools/commands.h"

namespace hanimcap::cli {
namespace {

namespace fs = std::filesystem;

hanim::Motion ReadMotion(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  return hanim::ReadMotionJson(in, path);
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  struct Args {
    std::string session;
    std::string motion;
    std::string subject;
    bool table = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("eval", "Compare a solved motion with a rendered session's truth (JSON)");
  cmd->add_option("SESSION", args->session, "A session rendered by `hanimcap render` (it has truth/)")->required();
  cmd->add_option("MOTION", args->motion, "The solved motion (hanimcap's motion .json)")->required();
  cmd->add_option("--subject", args->subject,
                  "The subject the motion was solved with (subject.yaml); default: the session's true subject");
  cmd->add_flag("--table", args->table, "Also a table for people, on stderr (the JSON stays alone on stdout)");
  cmd->callback([args] {
    if (fs::path(args->motion).extension() != ".json")
      throw UsageError(args->motion +
                       ": eval reads hanimcap's motion .json (write one with `hanimcap solve --out M.json`)");
    if (!fs::is_directory(args->session)) throw std::runtime_error("session folder " + args->session + " not found");
    const fs::path truth_dir = fs::path(args->session) / "truth";
    for (const char* file : {"motion.json", "subject.yaml"}) {
      if (!fs::is_regular_file(truth_dir / file))
        throw std::runtime_error(
            (truth_dir / file).string() + " not found: the session has no ground truth to compare with. " +
            "Only sessions rendered by `hanimcap render` carry truth/; evaluate against one of those");
    }
    const hanim::Subject truth_subject = hanim::ReadSubject((truth_dir / "subject.yaml").string());
    const hanim::Motion truth = ReadMotion((truth_dir / "motion.json").string());
    const hanim::Motion estimate = ReadMotion(args->motion);
    hanim::Subject est_subject = args->subject.empty() ? truth_subject : hanim::ReadSubject(args->subject);
    // The subject's proportions, at the estimate's level of articulation (scales are per H-Anim 1.1
    // segment, whatever the LOA).
    est_subject.loa = estimate.loa;
    est_subject.table = estimate.table;
    const solve::MotionError e =
        solve::EvaluateMotion(hanim::MakeBody(truth_subject), truth, hanim::MakeBody(est_subject), estimate);
    nlohmann::ordered_json per_joint = nlohmann::ordered_json::object();
    for (const solve::JointError& j : e.per_joint)
      per_joint[j.joint] = {{"mpjpe_mm", j.mpjpe_mm}, {"angle_rmse_deg", j.angle_rmse_deg}};
    const nlohmann::ordered_json out = {{"mpjpe_mm", e.mpjpe_mm},
                                        {"joint_angle_rmse_deg", e.joint_angle_rmse_deg},
                                        {"per_joint", per_joint},
                                        {"frames", e.frames},
                                        {"unmatched_frames", e.unmatched_frames}};
    std::printf("%s\n", out.dump().c_str());
    if (!args->table) return;
    std::fprintf(stderr, "%-14s %10s %12s\n", "joint", "error mm", "angle deg");
    for (const solve::JointError& j : e.per_joint)
      std::fprintf(stderr, "%-14s %10.1f %12.2f\n", j.joint.c_str(), j.mpjpe_mm, j.angle_rmse_deg);
    std::fprintf(stderr, "%-14s %10.1f %12.2f   (MPJPE and joint-angle RMSE over %d frames)\n", "all", e.mpjpe_mm,
                 e.joint_angle_rmse_deg, e.frames);
  });
}

}  // namespace hanimcap::cli

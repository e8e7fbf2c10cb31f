// hanimcap info SESSION [--json] [--decode]: what a recorded session holds and what is wrong with it.
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "capture/session_reader.h"
#include "capture/session_stats.h"
#include "tools/commands.h"

namespace hanimcap::cli {
namespace {

constexpr size_t kGapsShown = 10;  // in the text; --json lists all of them

std::string Optional(const std::string& s) { return s.empty() ? "-" : s; }

std::string Bytes(uint64_t n) {
  char buf[32];
  if (n >= 10u << 20)
    std::snprintf(buf, sizeof buf, "%.1f MiB", double(n) / (1 << 20));
  else if (n >= 10u << 10)
    std::snprintf(buf, sizeof buf, "%.1f KiB", double(n) / (1 << 10));
  else
    std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(n));
  return buf;
}

void PrintText(const capture::SessionReader& reader, const std::vector<capture::StreamStats>& stats, bool decoded) {
  const capture::SessionManifest& m = reader.manifest();
  std::printf("session %s  (%s v%d, created %s by %s)\n", reader.folder().c_str(), capture::kSessionFormatName,
              m.version, Optional(m.created).c_str(), Optional(m.created_by).c_str());
  std::printf("rig %s  markers %s  truth %s\n", Optional(m.rig).c_str(), Optional(m.markers).c_str(),
              Optional(m.truth).c_str());
  for (size_t c = 0; c < reader.cameras().size(); ++c) {
    const capture::CameraInfo& cam = reader.cameras()[c];
    const capture::StreamStats& st = stats[c];
    std::printf("\ncamera %zu  %s  %dx%d %s  %g fps  device %s  file %s (%s)\n", c, cam.name.c_str(), cam.width,
                cam.height, capture::PixelFormatName(cam.format), cam.fps, Optional(cam.device).c_str(),
                m.cameras[c].file.c_str(), Bytes(reader.file_size(int(c))).c_str());
    if (st.frames == 0) {
      std::printf("  no frames\n");
      continue;
    }
    std::printf("  frames %zu  seq %llu-%llu  duration %.3f s  (%.2f fps measured)\n", st.frames,
                static_cast<unsigned long long>(st.first_seq), static_cast<unsigned long long>(st.last_seq),
                st.duration_s, st.measured_fps);
    if (st.gaps.empty()) {
      std::printf("  gaps: none\n");
    } else {
      std::printf("  gaps: %zu, %llu frame(s) missing:", st.gaps.size(),
                  static_cast<unsigned long long>(st.missing_frames));
      for (size_t i = 0; i < st.gaps.size() && i < kGapsShown; ++i)
        std::printf("%s after seq %llu (%llu missing)", i ? "," : "",
                    static_cast<unsigned long long>(st.gaps[i].after_seq),
                    static_cast<unsigned long long>(st.gaps[i].missing));
      if (st.gaps.size() > kGapsShown) std::printf(", ... (--json lists all)");
      std::printf("\n");
    }
    if (st.seq_not_increasing) std::printf("  seq not increasing: %zu time(s)\n", st.seq_not_increasing);
    if (st.frames > 1)
      std::printf("  interval: mean %.3f ms  min %.3f ms  max %.3f ms  jitter (std) %.3f ms\n",
                  st.interval_mean_s * 1e3, st.interval_min_s * 1e3, st.interval_max_s * 1e3, st.interval_std_s * 1e3);
    if (st.time_going_back) std::printf("  timestamp going back: %zu time(s)\n", st.time_going_back);
    if (st.error_flagged) std::printf("  frames flagged as errors by the driver: %zu\n", st.error_flagged);
  }
  std::printf("\n");
  if (reader.damage().empty()) {
    std::printf("damage: none\n");
  } else {
    std::printf("damage: %zu problem(s)\n", reader.damage().size());
    for (const capture::Damage& d : reader.damage())
      std::printf("  %s offset %llu: %s\n", reader.manifest().cameras[d.camera].file.c_str(),
                  static_cast<unsigned long long>(d.offset), d.what.c_str());
  }
  if (decoded) {
    std::printf("decode failures: %zu\n", reader.decode_failures().size());
    for (const capture::DecodeFailure& f : reader.decode_failures())
      std::printf("  %s frame %zu (seq %llu): %s\n", reader.cameras()[f.camera].name.c_str(), f.index,
                  static_cast<unsigned long long>(f.seq), f.what.c_str());
  }
}

nlohmann::json ToJson(const capture::SessionReader& reader, const std::vector<capture::StreamStats>& stats,
                      bool decoded) {
  using nlohmann::json;
  const capture::SessionManifest& m = reader.manifest();
  json cameras = json::array();
  for (size_t c = 0; c < reader.cameras().size(); ++c) {
    const capture::CameraInfo& cam = reader.cameras()[c];
    const capture::StreamStats& st = stats[c];
    json gaps = json::array();
    for (const capture::SequenceGap& g : st.gaps)
      gaps.push_back(
          {{"index", g.index}, {"after_seq", g.after_seq}, {"next_seq", g.next_seq}, {"missing", g.missing}});
    cameras.push_back({{"index", c},
                       {"name", cam.name},
                       {"width", cam.width},
                       {"height", cam.height},
                       {"fps", cam.fps},
                       {"pixel_format", capture::PixelFormatName(cam.format)},
                       {"device", cam.device},
                       {"file", m.cameras[c].file},
                       {"file_bytes", reader.file_size(int(c))},
                       {"frames", st.frames},
                       {"payload_bytes", st.payload_bytes},
                       {"first_seq", st.first_seq},
                       {"last_seq", st.last_seq},
                       {"duration_s", st.duration_s},
                       {"measured_fps", st.measured_fps},
                       {"missing_frames", st.missing_frames},
                       {"gaps", gaps},
                       {"seq_not_increasing", st.seq_not_increasing},
                       {"interval_ms",
                        {{"mean", st.interval_mean_s * 1e3},
                         {"min", st.interval_min_s * 1e3},
                         {"max", st.interval_max_s * 1e3},
                         {"std", st.interval_std_s * 1e3}}},
                       {"time_going_back", st.time_going_back},
                       {"error_flagged", st.error_flagged}});
  }
  json damage = json::array();
  for (const capture::Damage& d : reader.damage())
    damage.push_back({{"camera", reader.cameras()[d.camera].name},
                      {"file", m.cameras[d.camera].file},
                      {"offset", d.offset},
                      {"what", d.what}});
  json j = {{"session", reader.folder()}, {"format", capture::kSessionFormatName},
            {"version", m.version},       {"created", m.created},
            {"created_by", m.created_by}, {"rig", m.rig},
            {"markers", m.markers},       {"truth", m.truth},
            {"cameras", cameras},         {"damage", damage}};
  if (decoded) {
    json failures = json::array();
    for (const capture::DecodeFailure& f : reader.decode_failures())
      failures.push_back(
          {{"camera", reader.cameras()[f.camera].name}, {"index", f.index}, {"seq", f.seq}, {"what", f.what}});
    j["decode_failures"] = failures;
  }
  return j;
}

}  // namespace

void AddInfoCommand(CLI::App& app) {
  struct Args {
    std::string session;
    bool json = false;
    bool decode = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "info", "Describe a recorded session: cameras, frame counts, duration, dropped frames, timing, damage");
  cmd->add_option("SESSION", args->session, "Session folder")->required();
  cmd->add_flag("--json", args->json, "One JSON object instead of text");
  cmd->add_flag("--decode", args->decode, "Also decode every frame and report the ones that fail");
  cmd->callback([args] {
    capture::SessionReader reader(args->session);  // verifies every record's checksum
    std::vector<capture::StreamStats> stats;
    for (size_t c = 0; c < reader.cameras().size(); ++c)
      stats.push_back(capture::ComputeStreamStats(reader.records(int(c))));
    if (args->decode)
      for (size_t c = 0; c < reader.cameras().size(); ++c)
        for (size_t i = 0; i < reader.num_frames(int(c)); ++i) reader.ReadFrame(int(c), i);
    if (args->json) {
      std::printf("%s\n", ToJson(reader, stats, args->decode).dump(2).c_str());
    } else {
      PrintText(reader, stats, args->decode);
    }
  });
}

}  // namespace hanimcap::cli

// hanimcap extract SESSION --camera C --frames A-B --out DIR: decoded frames as PNG files.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "capture/session_reader.h"
#include "tools/commands.h"

namespace hanimcap::cli {
namespace {

// "A-B" (inclusive) or "A": frame indices, not sequence numbers.
void ParseRange(const std::string& text, size_t* first, size_t* last) {
  auto number = [&text](const std::string& s) -> size_t {
    if (s.empty() || s.size() > 12 || s.find_first_not_of("0123456789") != std::string::npos)
      throw UsageError("--frames " + text + ": expected A-B or A (frame indices, 0-based)");
    return std::stoull(s);
  };
  const size_t dash = text.find('-');
  *first = number(text.substr(0, dash));
  *last = dash == std::string::npos ? *first : number(text.substr(dash + 1));
  if (*last < *first) throw UsageError("--frames " + text + ": the range ends before it starts");
}

// By name first, since a camera may well be called "0"; then by index.
int ResolveCamera(const capture::SessionReader& reader, const std::string& which) {
  if (const int c = reader.FindCamera(which); c >= 0) return c;
  if (!which.empty() && which.size() < 6 && which.find_first_not_of("0123456789") == std::string::npos) {
    const int c = std::stoi(which);
    if (c < int(reader.cameras().size())) return c;
  }
  std::string names;
  for (size_t c = 0; c < reader.cameras().size(); ++c)
    names += (c ? ", " : "") + std::to_string(c) + " " + reader.cameras()[c].name;
  throw UsageError("--camera " + which + ": no such camera (the session has " + names + ")");
}

}  // namespace

void AddExtractCommand(CLI::App& app) {
  struct Args {
    std::string session;
    std::string camera;
    std::string frames;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("extract", "Write frames of one camera of a session as grayscale PNG files");
  cmd->add_option("SESSION", args->session, "Session folder")->required();
  cmd->add_option("--camera", args->camera, "Camera name or index")->required();
  cmd->add_option("--frames", args->frames, "Frame indices A-B (inclusive, 0-based) or A")->required();
  cmd->add_option("--out", args->out, "Folder for the PNG files (created if missing)")->required();
  cmd->callback([args] {
    size_t first = 0, last = 0;
    ParseRange(args->frames, &first, &last);
    // Checksums of the frames written are checked as they are read; the rest need not be read.
    capture::SessionReaderOptions options;
    options.verify_payloads = false;
    capture::SessionReader reader(args->session, options);
    const int camera = ResolveCamera(reader, args->camera);
    const capture::CameraInfo& cam = reader.cameras()[camera];
    const size_t n = reader.num_frames(camera);
    if (last >= n)
      throw UsageError("--frames " + args->frames + ": camera " + cam.name + " has " + std::to_string(n) + " frames" +
                       (n ? " (0-" + std::to_string(n - 1) + ")" : std::string()));
    if (!reader.damage().empty())
      std::fprintf(stderr, "note: %zu damage report(s) in this session; see hanimcap info %s\n", reader.damage().size(),
                   args->session.c_str());

    std::error_code ec;
    std::filesystem::create_directories(args->out, ec);
    if (ec) throw std::runtime_error("cannot create folder " + args->out + ": " + ec.message());
    // File names from the camera's frame file ("cam0.frames" -> cam0_000012.png): always a
    // plain name, whatever the camera is called.
    const std::string stem = std::filesystem::path(reader.manifest().cameras[camera].file).stem().string();
    size_t written = 0, failed = 0;
    for (size_t i = first; i <= last; ++i) {
      const capture::Frame f = reader.ReadFrame(camera, i);
      if (f.gray.empty()) {
        std::string why = "payload checksum mismatch";
        for (const capture::DecodeFailure& d : reader.decode_failures())
          if (d.camera == camera && d.index == i) why = d.what;
        std::fprintf(stderr, "frame %zu (seq %llu): not written: %s\n", i, static_cast<unsigned long long>(f.seq),
                     why.c_str());
        ++failed;
        continue;
      }
      char name[64];
      std::snprintf(name, sizeof name, "_%06zu.png", i);
      const std::string path = (std::filesystem::path(args->out) / (stem + name)).string();
      if (!cv::imwrite(path, f.gray)) throw std::runtime_error("cannot write " + path);
      ++written;
    }
    std::printf("wrote %zu PNG file(s) of camera %s, frames %zu-%zu, to %s\n", written, cam.name.c_str(), first, last,
                args->out.c_str());
    if (failed) throw std::runtime_error(std::to_string(failed) + " frame(s) could not be decoded (listed above)");
  });
}

}  // namespace hanimcap::cli

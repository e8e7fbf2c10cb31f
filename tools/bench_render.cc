#include "tools/bench_render.h"

#include <cstdio>
#include <filesystem>

#include "tools/progress.h"

namespace hanimcap {

synth::SessionRenderSummary RenderBenchSession(
    const std::string& bench, const std::string& label, const std::string& folder, bool quiet,
    synth::SessionRenderOptions options,
    const std::function<synth::SessionRenderSummary(const synth::SessionRenderOptions&)>& render) {
  std::filesystem::remove_all(folder);
  Progress progress("render " + label, quiet);
  options.progress = [&progress](int done, int total) { progress.Update(done, total); };
  const synth::SessionRenderSummary s = render(options);
  progress.Finish();
  if (!quiet)
    std::fprintf(stderr, "%s: %s: %d images in %s\n", bench.c_str(), label.c_str(), s.images_written, folder.c_str());
  return s;
}

}  // namespace hanimcap

#include "bench/bench_session.h"

#include <filesystem>

namespace hanimcap::bench {

synth::SessionRenderSummary RenderBenchSession(
    const std::string& bench, const std::string& label, const std::string& folder, const pipeline::Observer& observer,
    synth::SessionRenderOptions options,
    const std::function<synth::SessionRenderSummary(const synth::SessionRenderOptions&)>& render) {
  std::filesystem::remove_all(folder);
  const std::string step = "render " + label;
  options.progress = [&](int done, int total) { observer.Progress(step, done, total); };
  const synth::SessionRenderSummary s = render(options);
  observer.End(step);
  observer.Stage(bench + ": " + label + ": " + std::to_string(s.images_written) + " images in " + folder);
  return s;
}

}  // namespace hanimcap::bench

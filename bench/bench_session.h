// Rendering a benchmark's session: into a fresh folder, with progress and one stage line.
#pragma once

#include <functional>
#include <string>

#include "pipeline/observer.h"
#include "synth/session_render.h"

namespace hanimcap::bench {

// Removes what an earlier run left in `folder`, then runs `render` with `options`, its progress
// labelled "render <label>"; `bench` names the benchmark in the stage line ("bench calib").
synth::SessionRenderSummary RenderBenchSession(
    const std::string& bench, const std::string& label, const std::string& folder, const pipeline::Observer& observer,
    synth::SessionRenderOptions options,
    const std::function<synth::SessionRenderSummary(const synth::SessionRenderOptions&)>& render);

}  // namespace hanimcap::bench

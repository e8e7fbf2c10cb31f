// Rendering a benchmark's session: into a fresh folder, with the progress display and one stage line.
#pragma once

#include <functional>
#include <string>

#include "synth/session_render.h"

namespace hanimcap {

// Removes what an earlier run left in `folder`, then runs `render` with `options` and a progress
// display labelled "render <label>"; `bench` names the benchmark in the stage line ("bench calib").
synth::SessionRenderSummary RenderBenchSession(
    const std::string& bench, const std::string& label, const std::string& folder, bool quiet,
    synth::SessionRenderOptions options,
    const std::function<synth::SessionRenderSummary(const synth::SessionRenderOptions&)>& render);

}  // namespace hanimcap

// CPU time of the calling thread: what speed figures count, so that other threads' work (capture,
// detection, other solves) and waiting do not enter them.
#pragma once

namespace hanimcap::util {

double ThreadCpuSeconds();  // CLOCK_THREAD_CPUTIME_ID, in seconds

}  // namespace hanimcap::util

#pragma once
// The held-out stage of a GA run: after the last generation, the best distinct genotypes of the
// generation before (the checkpoint's last_top) are scored once more on trials the training
// never used, and the best of them on those trials is the run's answer (best.json). Internal to
// the ga library; run_evolution (run.cpp) calls it.

#include "ga/objective.h"
#include "ga/run.h"
#include "ga/run_folder.h"

namespace swarmtune::ga {

// Scores the finalists with `held_out` (round 0, one batch), appends their lines and writes
// best.json through `folder`. A stop request (hooks.stop_requested, or fitness::Stopped thrown by
// the objective) returns with stopped_in_held_out set and nothing written: the checkpoint already
// holds the run, and a resume redoes the stage.
RunOutcome held_out_stage(const RunSpec& spec, RunFolder& folder, const Objective& held_out, const RunHooks& hooks);

}  // namespace swarmtune::ga

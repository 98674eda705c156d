#pragma once
// The paper's fitness: n · (1 − s/T) · (d/T) · c, 0 when no trial chose.

#include <span>

#include "fitness/choice.h"

namespace swarmtune::fitness {

struct FitnessSummary {
  double fitness = 0.0;
  double n = 0.0;  // fraction of trials with a collective choice
  double s = 0.0;  // s, mean start of the choices (over trials that chose)
  double d = 0.0;  // s, mean duration of the choices
  double c = 0.0;  // fraction of choices that are the target
  double T = 0.0;  // s, mean trial duration
  int trials = 0;
  int choices = 0;
  double ci_low = 0.0;  // 95% confidence interval of the fitness over trials
  double ci_high = 0.0;
};

FitnessSummary paper_fitness(std::span<const TrialRecord> trials);

}  // namespace swarmtune::fitness

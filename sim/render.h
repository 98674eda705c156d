#pragma once
// Pictures of one run: a static SVG (arena, resources, every robot's trail, final positions)
// and a self-contained HTML page that replays the run like the paper's Videos S1/S2.

#include <string>
#include <vector>

#include "sim/trace.h"
#include "sim/world.h"

namespace swarmtune::sim {

struct RunPicture {
  std::string title;
  double arena_radius = 1.0;   // m
  double body_radius = 0.035;  // m
  std::vector<PlacedResource> resources;
  std::vector<PoseSample> poses;  // sorted by time, then robot
  int robots = 0;
};

std::string render_svg(const RunPicture& picture);
// One HTML file, no external resources: a canvas animation with play/pause, speed and a time
// slider, robots coloured by controller state, and the occupancy counts over time.
std::string render_replay_html(const RunPicture& picture, const OccupancyTrace& trace);

}  // namespace swarmtune::sim

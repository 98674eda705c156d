#include "ga/genotype.h"

#include <algorithm>
#include <stdexcept>

namespace swarmtune::ga {

std::string_view to_string(RhoEncoding encoding) { return encoding == RhoEncoding::log10 ? "log10" : "linear"; }

RhoEncoding parse_rho_encoding(std::string_view text, std::string_view field) {
  if (text == "log10" || text == "log") return RhoEncoding::log10;
  if (text == "linear") return RhoEncoding::linear;
  throw std::invalid_argument(std::string(field) + " = \"" + std::string(text) +
                              "\" is not an encoding; allowed: \"log10\", \"linear\"");
}

double clip(double value, double lo, double hi) { return std::clamp(value, lo, hi); }

}  // namespace swarmtune::ga

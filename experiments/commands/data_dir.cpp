#include "experiments/commands/data_dir.h"

#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

namespace swarmtune::cli {

std::filesystem::path data_dir() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path installed =
      ec ? fs::path() : exe.parent_path().parent_path() / SWARMTUNE_INSTALL_DATADIR / "swarmtune";
  if (!installed.empty() && fs::is_directory(installed / "runs")) return installed;
  const fs::path source = fs::path(SWARMTUNE_SOURCE_DIR) / "experiments";
  if (fs::is_directory(source / "runs")) return source;
  throw std::runtime_error(
      fmt::format("no run files: looked in {} (installed layout) and {} (the source tree this "
                  "binary was built from); run `cmake --install BUILD --prefix PREFIX` or pass "
                  "--config FILE",
                  installed.string(), source.string()));
}

}  // namespace swarmtune::cli

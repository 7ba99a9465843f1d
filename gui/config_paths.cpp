// SPDX-License-Identifier: GPL-3.0-or-later
#include "config_paths.hpp"

#include <QCoreApplication>
#include <filesystem>

namespace morepucks::gui {

std::string configDir() {
  namespace fs = std::filesystem;
  const fs::path exe_dir = QCoreApplication::applicationDirPath().toStdString();
  for (const fs::path& candidate : {fs::current_path() / "config", exe_dir / MOREPUCKS_INSTALLED_CONFIG_DIR,
                                    exe_dir / "../../config", fs::path(MOREPUCKS_CONFIG_DIR)}) {
    if (fs::exists(candidate / "experiments")) {
      return fs::weakly_canonical(candidate).string();
    }
  }
  return MOREPUCKS_CONFIG_DIR;
}

std::string demoExperiment() {
  return configDir() + "/experiments/sim-rendezvous.json";
}

}  // namespace morepucks::gui

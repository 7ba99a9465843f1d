// SPDX-License-Identifier: GPL-3.0-or-later
#include "config_paths.hpp"

#include <QCoreApplication>
#include <filesystem>

namespace morepucks::gui {

std::string configDir() {
  namespace fs = std::filesystem;
  for (const fs::path& candidate :
       {fs::current_path() / "config", fs::path(QCoreApplication::applicationDirPath().toStdString()) / "../../config",
        fs::path(MOREPUCKS_CONFIG_DIR)}) {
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

// SPDX-License-Identifier: GPL-3.0-or-later
#include "plugin_settings.hpp"

#include <QInputDialog>
#include <QSettings>

#include "morepucks/control/plugin_loader.hpp"

namespace morepucks::gui {

namespace {
constexpr const char* kKey = "plugins/folders";
}

QStringList pluginFolders() {
  return QSettings().value(kKey).toStringList();
}

void setPluginFolders(const QStringList& folders) {
  QSettings().setValue(kKey, folders);
}

QStringList loadPluginPaths(const QStringList& paths) {
  QStringList refusals;
  for (const QString& path : paths) {
    try {
      (void)control::loadPlugins(path.toStdString());
    } catch (const control::PluginError& e) {
      refusals << QString::fromStdString(e.what());
    }
  }
  return refusals;
}

QStringList editPluginFolders(QWidget* parent) {
  bool ok = false;
  const QString text = QInputDialog::getMultiLineText(
      parent, "Plugin folders",
      "Controller plugins (.so files, or folders of them), one per line. Loaded now and at every start;\n"
      "a plugin cannot be unloaded: removing one takes effect at the next start.",
      pluginFolders().join('\n'), &ok);
  if (!ok) {
    return {};
  }
  QStringList folders;
  for (const QString& line : text.split('\n')) {
    if (!line.trimmed().isEmpty()) {
      folders << line.trimmed();
    }
  }
  setPluginFolders(folders);
  return loadPluginPaths(folders);
}

}  // namespace morepucks::gui

// SPDX-License-Identifier: GPL-3.0-or-later
// The GUI's controller plugin folders: persisted with QSettings ("plugins/folders"), loaded at start
// and edited in File > Plugin folders....
#pragma once

#include <QString>
#include <QStringList>

class QWidget;

namespace morepucks::gui {

QStringList pluginFolders();
void setPluginFolders(const QStringList& folders);

/// Loads each plugin file or folder; returns one line per refusal (empty: all loaded).
QStringList loadPluginPaths(const QStringList& paths);

/// The editor: one path per line; the new list is saved and loaded at once. Returns the refusals.
QStringList editPluginFolders(QWidget* parent);

}  // namespace morepucks::gui

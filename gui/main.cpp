// SPDX-License-Identifier: GPL-3.0-or-later
// Placeholder GUI: shows the registered control functions. The full GUI (virtual robots, live arena,
// plots) is tracked as its own issue; until then the main job is the headless simulation.
#include <QApplication>
#include <QLabel>
#include <QListWidget>
#include <QVBoxLayout>
#include <QWidget>

#include "morepucks/control/registry.hpp"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QWidget window;
  window.setWindowTitle("MORE-pucks");
  auto* layout = new QVBoxLayout(&window);
  layout->addWidget(new QLabel("MORE-pucks: the full GUI is not built yet. Registered control functions:"));
  auto* list = new QListWidget;
  for (const auto& info : morepucks::control::ControllerRegistry::instance().all()) {
    list->addItem(QString::fromStdString(info.name + " - " + info.summary));
  }
  layout->addWidget(list);
  window.resize(640, 360);
  window.show();
  return QApplication::exec();
}

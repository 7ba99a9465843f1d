// SPDX-License-Identifier: GPL-3.0-or-later
// MainWindow's experiment editing: the robot tree, adding and removing robots, controllers and
// widgets, opening and saving experiment files. Each change goes to the window's
// app::ExperimentEditor and, when the runtime takes it, to the runtime.
#include <QFileDialog>
#include <QMessageBox>
#include <QSettings>
#include <QStatusBar>

#include "main_window.hpp"

namespace morepucks::gui {

void MainWindow::rememberRecent(const QString& path) {
  QSettings settings;
  QStringList list = settings.value("recent").toStringList();
  list.removeAll(path);
  list.prepend(path);
  while (list.size() > 8) {
    list.removeLast();
  }
  settings.setValue("recent", list);
}

bool MainWindow::saveExperimentTo(const QString& path) {
  try {
    app::saveExperiment(editor_.experiment(), path.toStdString());
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Cannot save", e.what());
    return false;
  }
  rememberRecent(path);
  statusBar()->showMessage("saved " + path, 4000);
  return true;
}

void MainWindow::saveExperimentAs() {
  const QString path = QFileDialog::getSaveFileName(this, "Save experiment", "experiment.json", "Experiments (*.json)");
  if (!path.isEmpty()) {
    saveExperimentTo(path);
  }
}

void MainWindow::openExperiment(const QString& chosen) {
  const QString path = chosen.isEmpty()
                           ? QFileDialog::getOpenFileName(this, "Open experiment", QString(), "Experiments (*.json)")
                           : chosen;
  if (path.isEmpty()) {
    return;
  }
  try {
    auto* next = new MainWindow(app::loadExperiment(path.toStdString()), std::string());
    next->setAttribute(Qt::WA_DeleteOnClose);
    next->show();
    close();
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Cannot open experiment", e.what());
  }
}

void MainWindow::refreshTree() {
  const int selected = tree_->currentItem() != nullptr ? tree_->currentItem()->text(0).toInt() : -1;
  tree_->clear();
  for (const auto& r : editor_.experiment().robots) {
    auto* item = new QTreeWidgetItem({QString::number(r.id.value), QString::fromStdString(r.name),
                                      QString::fromStdString(r.port), QString::fromStdString(r.controller), "-"});
    for (const auto& w : r.widgets) {
      auto* child = new QTreeWidgetItem({QString::number(r.id.value), QString(app::toString(w)) + " widget"});
      item->addChild(child);
    }
    tree_->addTopLevelItem(item);
    item->setExpanded(false);
    if (r.id.value == selected) {
      tree_->setCurrentItem(item);
    }
  }
}

void MainWindow::selectRobot(int id) {
  const app::Experiment& e = editor_.experiment();
  if (const app::ExperimentRobot* r = editor_.robot(RobotId{id})) {
    panel_->setRobot(*r);
    const int index = e.vision.indexOf(r->id);
    if (index >= 0) {
      panel_->setColour(e.vision.robots[static_cast<std::size_t>(index)].color);
    }
  }
  for (int i = 0; i < tree_->topLevelItemCount(); ++i) {
    if (tree_->topLevelItem(i)->text(0).toInt() == id && tree_->currentItem() != tree_->topLevelItem(i)) {
      tree_->setCurrentItem(tree_->topLevelItem(i));
    }
  }
}

bool MainWindow::addNextRobot() {
  std::vector<Vec2> taken;
  if (auto s = runtime_->latestSnapshot()) {
    for (const auto& o : s->robots) {
      if (o.visible) {
        taken.push_back(o.pose.position());
      }
    }
  }
  const std::optional<app::ExperimentRobot> robot = editor_.nextRobot(taken);
  if (!robot) {
    statusBar()->showMessage("every configured marker colour is in use; add a colour to the vision config first", 5000);
    return false;
  }
  try {
    editor_.addRobot(*robot);
    runtime_->addRobot(*robot);
  } catch (const std::exception& e) {
    editor_.removeRobot(robot->id);
    QMessageBox::warning(this, "Cannot add robot", e.what());
    return false;
  }
  refreshTree();
  return true;
}

bool MainWindow::removeSelectedRobot() {
  if (tree_->currentItem() == nullptr) {
    return false;
  }
  const RobotId id{tree_->currentItem()->text(0).toInt()};
  const bool ok = runtime_->removeRobot(id);
  editor_.removeRobot(id);
  panel_->clearRobot();
  refreshTree();
  return ok;
}

void MainWindow::applyController(RobotId id, const std::string& name, const control::ParamSet& params) {
  try {
    if (!editor_.setController(id, name, params) || !runtime_->setController(id, name, params)) {
      return;
    }
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Controller not applied", e.what());
    return;
  }
  refreshTree();
  statusBar()->showMessage(QString("robot %1 now runs %2").arg(id.value).arg(QString::fromStdString(name)), 4000);
}

bool MainWindow::setRobotWidgets(RobotId id, const std::vector<app::WidgetKind>& widgets) {
  if (!editor_.setWidgets(id, widgets)) {
    return false;
  }
  if (panel_->robot() == id && panel_->widgets() != widgets) {
    panel_->setWidgets(widgets);
  }
  refreshTree();
  return true;
}

bool MainWindow::exportPlotCsv(const QString& path) const {
  return plots_->exportCsv(path);
}

}  // namespace morepucks::gui

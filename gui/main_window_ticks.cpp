// SPDX-License-Identifier: GPL-3.0-or-later
// MainWindow's refreshes: each snapshot in the live view and robot panel, and the timers that plot
// the queued control steps (routed by PlotRouter), show the odometry preview and the status line.
#include <QStatusBar>
#include <algorithm>
#include <set>

#include "morepucks/model/geometry.hpp"

#include "main_window.hpp"
#include "plot_router.hpp"

namespace morepucks::gui {

void MainWindow::onPlotTick() {
  std::deque<app::ControlReport> reports;
  {
    std::lock_guard<std::mutex> lock(reports_mutex_);
    reports.swap(reports_);
  }
  if (runtime_->state() == app::RuntimeState::ready || reports.empty()) {
    return;
  }
  const ViewMarks marks = PlotRouter::viewMarks(reports.back());
  view_->setTargets(marks.targets);
  view_->setCurveMembership(marks.curves);
  view_->setFiltered(marks.filtered);
  for (const auto& r : reports) {
    for (const PlotPoint& p : PlotRouter::route(r)) {
      plots_->append(QString::fromStdString(p.plot), QString::fromStdString(p.series), p.t_s, p.value);
    }
  }
  plots_->follow(toSeconds(reports.back().tick.stamp));
}

void MainWindow::onPreviewTick() {
  if (!panel_->odometryShown() || runtime_->state() == app::RuntimeState::ready) {
    return;
  }
  std::optional<vision::MarkerPreview> preview;
  try {
    std::lock_guard<std::mutex> lock(frame_mutex_);
    preview = runtime_->markerPreview(last_frame_, panel_->robot(), 24);
  } catch (const std::exception& e) {
    statusBar()->showMessage(QString("odometry preview: %1").arg(e.what()), 5000);
  }
  panel_->updatePreview(preview);
}

void MainWindow::onSnapshot(const WorldSnapshot& s) {
  ++snapshots_;
  std::map<int, std::string> stopped;
  std::map<int, std::string> gate = gates();
  for (const auto& [id, g] : gate) {
    if (g != "none") {
      stopped[id] = g;
    }
  }
  view_->setStopped(stopped);
  std::map<int, QRectF> rois;
  std::set<int> lost;  // of the run's robots (the vision config may list markers the run does not use)
  const std::vector<RobotId> in_run = runtime_->robots();
  if (const auto track = runtime_->latestTrack()) {
    for (const auto& r : track->robots) {
      if (!r.roi_px.empty()) {
        rois[r.id.value] = QRectF(r.roi_px.x, r.roi_px.y, r.roi_px.width, r.roi_px.height);
      }
      if (r.lost && std::find(in_run.begin(), in_run.end(), r.id) != in_run.end()) {
        lost.insert(r.id.value);
      }
      if (r.id == panel_->robot()) {
        panel_->updateTracking(r);
      }
    }
  }
  view_->setRois(rois);
  view_->setLost(lost);
  view_->setSlipping(slips());
  view_->setSnapshot(s);
  if (panel_->robot().value >= 0) {
    panel_->updatePose(s.find(panel_->robot()),
                       gate.count(panel_->robot().value) ? gate[panel_->robot().value] : "none");
  }
}

void MainWindow::onStatusTick() {
  const log::RunMetrics m = runtime_->collectMetrics();
  const double t = runtime_->elapsedSeconds();
  showStatus(m, t);
  updateLinkStates(*m.arena);
  if (runtime_->state() != app::RuntimeState::ready) {
    plotGroup(*m.arena, t);
  }
}

void MainWindow::showStatus(const log::RunMetrics& run, double t) {
  const log::ArenaMetrics& m = *run.arena;
  fps_ = m.capture_fps;
  status_->setText(QString("%1 | t %2 s | %3 fps | frames %4 (dropped %5, view dropped %6) | capture→command p99 %7 "
                           "ms | safety stops %8")
                       .arg(app::toString(runtime_->state()))
                       .arg(t, 0, 'f', 1)
                       .arg(fps_, 0, 'f', 1)
                       .arg(m.frames_captured)
                       .arg(m.dropped_frames)
                       .arg(frames_dropped_.load())
                       .arg(m.capture_to_written.p99, 0, 'f', 2)
                       .arg(m.safety_stops));
  const control::SafetyFilterConfig& filter = editor_.experiment().safety_filter;
  status_->setText(status_->text() + (filter.enabled ? QString(" | safety filter on (D_s %1 m): %2 robot(s) filtered")
                                                           .arg(filter.safety_distance_m, 0, 'f', 2)
                                                           .arg(view_->filtered().size())
                                                     : QString(" | safety filter off")));
  if (const std::string failure = runtime_->failure(); !failure.empty()) {
    status_->setText(QString::fromStdString(failure) + " | " + status_->text());  // robots already stopped
  }
}

void MainWindow::updateLinkStates(const log::ArenaMetrics& m) {
  std::map<int, std::string> gate = gates();
  for (int i = 0; i < tree_->topLevelItemCount(); ++i) {
    auto* item = tree_->topLevelItem(i);
    const int rid = std::stoi(item->text(0).toStdString());
    const auto link = m.links.find(RobotId{rid});
    std::string state = link != m.links.end() ? link->second.state : "-";
    if (gate.count(rid) && gate[rid] != "none") {
      state += " / " + gate[rid];
    }
    if (link != m.links.end() && link->second.stop_unconfirmed) {
      state += " / stop NOT confirmed";  // the link goes on stopping it; the robot may be moving
    }
    item->setText(4, QString::fromStdString(state));
    if (panel_->robot().value == rid) {
      panel_->updateLink(link != m.links.end() ? log::toJson(link->second) : nlohmann::json());
    }
  }
}

void MainWindow::plotGroup(const log::ArenaMetrics& m, double t) {
  if (auto s = runtime_->latestSnapshot()) {
    if (const auto spread_m = visibleSpread(*s)) {
      plots_->append("group", "spread (m)", t, *spread_m);
    }
  }
  for (const auto& [id, link] : m.links) {
    plots_->append("links", QString("robot %1").arg(id.value), t, link.rtt_mean_ms);
  }
}

}  // namespace morepucks::gui

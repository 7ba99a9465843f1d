// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <QMap>
#include <QStringList>
#include <QTabWidget>
#include <QVector>

#include <QtCharts/QChartView>
#include <QtCharts/QLineSeries>
#include <QtCharts/QValueAxis>

namespace morepucks::gui {

/// One time plot: named series against experiment time, a rolling window, the y axis fitted to
/// what is shown. The full history of every series is kept (bounded) for CSV export.
class TimeChart : public QtCharts::QChartView {
  Q_OBJECT

 public:
  TimeChart(const QString& title, const QString& y_label, QWidget* parent = nullptr);
  /// Adds a point to a series' history (created on first use); shown at the next follow().
  void append(const QString& series, double t_s, double value);
  /// Shows the points added since the last call, scrolls to [t - window, t] and fits the y axis
  /// (unless the user zoomed in).
  void follow(double t_s);
  /// Redraws from the history (after a change of what is shown).
  void refresh();
  QStringList seriesNames() const { return history_.keys(); }
  const QVector<QPointF>& history(const QString& series) const;
  QString title() const { return title_; }
  QString yLabel() const { return y_label_; }

  static constexpr double kWindowS = 60.0;
  static constexpr int kMaxHistory = 200000;

 protected:
  void mouseDoubleClickEvent(QMouseEvent* event) override;  // double click: back to following
  void wheelEvent(QWheelEvent* event) override;             // wheel: zoom in time

 private:
  QString title_;
  QString y_label_;
  QtCharts::QValueAxis* x_;
  QtCharts::QValueAxis* y_;
  QMap<QString, QtCharts::QLineSeries*> series_;
  QMap<QString, QVector<QPointF>> history_;
  bool zoomed_ = false;
  bool dirty_ = false;
  double last_t_s_ = 0.0;
};

/// The plots of the main window, one tab each: group (spread, sensing-graph lambda_2 and
/// controllers' lambda_2 estimates), per-robot error (formation / goal / curve error reported by
/// the controllers), tracking error against the simulator's truth, command magnitudes, link
/// round-trip times and any other controller diagnostic.
class PlotPanel : public QTabWidget {
  Q_OBJECT

 public:
  explicit PlotPanel(QWidget* parent = nullptr);
  /// The chart of a tab ("group", "error", "tracking", "commands", "links", "diagnostics").
  TimeChart* chart(const QString& key) const { return charts_.value(key, nullptr); }
  void append(const QString& chart, const QString& series, double t_s, double value);
  /// Scrolls every chart to t.
  void follow(double t_s);
  bool paused() const { return paused_; }
  void setPaused(bool paused) { paused_ = paused; }
  /// Every series of every chart as CSV: plot,series,t_s,value. false when the file cannot be written.
  bool exportCsv(const QString& path) const;
  /// The chart shown now as PNG.
  bool exportPng(const QString& path) const;

 private:
  QMap<QString, TimeChart*> charts_;
  bool paused_ = false;
  double last_t_s_ = 0.0;
};

}  // namespace morepucks::gui

// SPDX-License-Identifier: GPL-3.0-or-later
#include "plot_panel.hpp"

#include <QFile>
#include <QTextStream>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

#include <QtCharts/QChart>

namespace morepucks::gui {

using namespace QtCharts;

// The chart goes to the view's constructor: setChart() would orphan the view's default chart.
TimeChart::TimeChart(const QString& title, const QString& y_label, QWidget* parent)
    : QChartView(new QChart, parent), title_(title), y_label_(y_label) {
  QChart* chart = this->chart();
  chart->setTitle(title);
  x_ = new QValueAxis;
  x_->setTitleText("t (s)");
  x_->setLabelFormat("%.0f");
  x_->setRange(0, 10);
  y_ = new QValueAxis;
  y_->setTitleText(y_label);
  y_->setLabelFormat("%.3g");
  y_->setRange(0, 1);
  chart->addAxis(x_, Qt::AlignBottom);
  chart->addAxis(y_, Qt::AlignLeft);
  chart->legend()->setAlignment(Qt::AlignRight);
  setRenderHint(QPainter::Antialiasing, false);
  setRubberBand(QChartView::RectangleRubberBand);  // drag to zoom; double click to follow again
  setMinimumHeight(250);
}

void TimeChart::append(const QString& name, double t_s, double value) {
  if (!std::isfinite(value) || !std::isfinite(t_s)) {
    return;  // a gap, never a made-up point
  }
  auto& h = history_[name];
  h.append(QPointF(t_s, value));
  if (h.size() > kMaxHistory) {
    h.remove(0, h.size() - kMaxHistory);
  }
  dirty_ = true;
}

const QVector<QPointF>& TimeChart::history(const QString& series) const {
  static const QVector<QPointF> kEmpty;
  auto it = history_.find(series);
  return it == history_.end() ? kEmpty : *it;
}

void TimeChart::follow(double t_s) {
  last_t_s_ = t_s;
  if (!dirty_) {
    return;
  }
  dirty_ = false;
  // One replace() per series and refresh: QtCharts recomputes a series' geometry on every change,
  // so appending point by point would cost O(points) each time.
  const double from = std::max(0.0, t_s - kWindowS);
  double lo = 0.0;
  double hi = 0.0;
  bool any = false;
  for (auto it = history_.begin(); it != history_.end(); ++it) {
    const QVector<QPointF>& h = it.value();
    const auto first = std::lower_bound(h.begin(), h.end(), from - 0.5 * kWindowS,
                                        [](const QPointF& p, double x) { return p.x() < x; });
    QVector<QPointF> shown(first, h.end());
    for (const QPointF& p : shown) {
      if (p.x() < from) continue;
      lo = any ? std::min(lo, p.y()) : p.y();
      hi = any ? std::max(hi, p.y()) : p.y();
      any = true;
    }
    auto s = series_.find(it.key());
    if (s == series_.end()) {
      auto* line = new QLineSeries;
      line->setName(it.key());
      chart()->addSeries(line);
      line->attachAxis(x_);
      line->attachAxis(y_);
      s = series_.insert(it.key(), line);
    }
    (*s)->replace(shown);
  }
  if (zoomed_ || chart()->isZoomed()) {
    zoomed_ = true;  // the user looks at something: leave the axes alone
    return;
  }
  x_->setRange(from, std::max(from + 10.0, t_s));
  if (any) {
    lo = std::min(lo, 0.0);  // magnitudes and errors read best from zero
    const double pad = std::max(1e-6, 0.08 * (hi - lo));
    y_->setRange(lo, hi + pad);
  }
}

void TimeChart::refresh() {
  dirty_ = true;
  follow(last_t_s_);
}

void TimeChart::mouseDoubleClickEvent(QMouseEvent* event) {
  chart()->zoomReset();
  zoomed_ = false;
  QChartView::mouseDoubleClickEvent(event);
}

void TimeChart::wheelEvent(QWheelEvent* event) {
  chart()->zoom(event->angleDelta().y() > 0 ? 1.25 : 0.8);
  zoomed_ = true;
  event->accept();
}

PlotPanel::PlotPanel(QWidget* parent) : QTabWidget(parent) {
  const struct {
    const char* key;
    const char* tab;
    const char* title;
    const char* y;
  } kCharts[] = {
      {"group", "Group", "Group spread and connectivity (sensing graph and controllers' estimates)", "m, λ2"},
      {"error", "Error", "Per-robot error reported by the controllers (formation / goal / curve)", "m"},
      {"tracking", "Tracking", "Tracked vs true position (simulated arena)", "mm"},
      {"commands", "Commands", "Forward speed sent to each robot", "m/s"},
      {"links", "Links", "Link round-trip time", "ms"},
      {"diagnostics", "Diagnostics", "Other diagnostics of the control functions", "value"},
  };
  for (const auto& c : kCharts) {
    auto* chart = new TimeChart(c.title, c.y);
    chart->setObjectName(QString("plot-") + c.key);
    charts_.insert(c.key, chart);
    addTab(chart, c.tab);
  }
  connect(this, &QTabWidget::currentChanged, this, [this](int) {
    if (auto* shown = qobject_cast<TimeChart*>(currentWidget())) {
      shown->follow(last_t_s_);
    }
  });
}

void PlotPanel::append(const QString& chart, const QString& series, double t_s, double value) {
  if (paused_) {
    return;
  }
  if (auto* c = charts_.value(chart, nullptr)) {
    c->append(series, t_s, value);
  }
}

void PlotPanel::follow(double t_s) {
  if (paused_) {
    return;
  }
  // Only the chart on screen is redrawn; the others catch up when their tab is shown.
  if (auto* shown = qobject_cast<TimeChart*>(currentWidget())) {
    shown->follow(t_s);
  }
  last_t_s_ = t_s;
}

bool PlotPanel::exportCsv(const QString& path) const {
  QFile file(path);
  if (!file.open(QIODevice::WriteOnly | QIODevice::Text | QIODevice::Truncate)) {
    return false;
  }
  QTextStream out(&file);
  out << "plot,series,t_s,value\n";
  for (auto it = charts_.begin(); it != charts_.end(); ++it) {
    for (const QString& name : it.value()->seriesNames()) {
      QString quoted = name;
      quoted.replace('"', "\"\"");
      for (const QPointF& p : it.value()->history(name)) {
        out << it.key() << ",\"" << quoted << "\"," << QString::number(p.x(), 'f', 4) << ","
            << QString::number(p.y(), 'g', 9) << "\n";
      }
    }
  }
  out.flush();
  return file.error() == QFile::NoError;
}

bool PlotPanel::exportPng(const QString& path) const {
  QWidget* shown = currentWidget();
  return shown != nullptr && shown->grab().save(path, "PNG");
}

}  // namespace morepucks::gui

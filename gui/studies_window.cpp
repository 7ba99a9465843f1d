// SPDX-License-Identifier: GPL-3.0-or-later
// The Studies window (see studies_window.hpp).
#include "studies_window.hpp"

#include <QDirIterator>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QSplitter>
#include <QTextBrowser>
#include <QTimer>
#include <QVBoxLayout>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "morepucks/model/error.hpp"
#include "morepucks/study/study.hpp"
#include "morepucks/study/summary.hpp"

namespace morepucks::gui {

StudiesWindow::StudiesWindow(QWidget* parent) : QWidget(parent) {
  setWindowTitle("MORE-pucks: studies");
  build();
  auto* timer = new QTimer(this);
  connect(timer, &QTimer::timeout, this, &StudiesWindow::poll);
  timer->start(200);
}

StudiesWindow::~StudiesWindow() {
  interrupt_ = true;
  if (worker_.joinable()) {
    worker_.join();
  }
}

void StudiesWindow::build() {
  auto* form = new QFormLayout;
  const auto withBrowse = [this](QLineEdit* edit, bool folder) {
    auto* row = new QHBoxLayout;
    auto* browse = new QPushButton("...");
    row->addWidget(edit);
    row->addWidget(browse);
    connect(browse, &QPushButton::clicked, this, [this, edit, folder]() {
      const QString p = folder ? QFileDialog::getExistingDirectory(this, "Study folder")
                               : QFileDialog::getOpenFileName(this, "Scenario", QString(), "Scenarios (*.json)");
      if (!p.isEmpty()) edit->setText(p);
    });
    return row;
  };
  scenario_ = new QLineEdit;
  compare_ = new QLineEdit;
  out_ = new QLineEdit;
  seeds_ = new QLineEdit("1-10");
  grid_ = new QPlainTextEdit;
  grid_->setPlaceholderText("/defaults/controller/params/gain_1_s=[0.5, 1.0]   (one axis per line)");
  grid_->setMaximumHeight(70);
  jobs_ = new QSpinBox;
  jobs_->setRange(1, 256);
  jobs_->setValue(static_cast<int>(std::max(1U, std::thread::hardware_concurrency())));
  form->addRow("Scenario", withBrowse(scenario_, false));
  form->addRow("Seeds (A-B or N)", seeds_);
  form->addRow("Grid", grid_);
  form->addRow("Compare with (optional)", withBrowse(compare_, false));
  form->addRow("Output folder", withBrowse(out_, true));
  form->addRow("Parallel runs", jobs_);
  run_ = new QPushButton("Run");
  stop_ = new QPushButton("Stop");
  auto* open = new QPushButton("Open study folder...");
  stop_->setEnabled(false);
  connect(run_, &QPushButton::clicked, this, [this]() { run(); });
  connect(stop_, &QPushButton::clicked, this, &StudiesWindow::stop);
  connect(open, &QPushButton::clicked, this, [this]() {
    const QString d = QFileDialog::getExistingDirectory(this, "Study folder");
    if (!d.isEmpty()) openStudy(d);
  });
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(run_);
  buttons->addWidget(stop_);
  buttons->addWidget(open);
  progress_ = new QProgressBar;
  status_ = new QLabel("Choose a scenario and run, or open a study folder.");
  status_->setWordWrap(true);
  summary_ = new QTextBrowser;
  plots_ = new QListWidget;
  plot_ = new QLabel;
  plot_->setMinimumSize(480, 300);
  plot_->setAlignment(Qt::AlignCenter);
  connect(plots_, &QListWidget::currentTextChanged, this,
          [this](const QString& rel) { showPlot(finished_dir_ + "/plots/" + rel); });
  auto* results = new QSplitter;
  results->addWidget(summary_);
  auto* right = new QSplitter(Qt::Vertical);
  right->addWidget(plots_);
  right->addWidget(plot_);
  results->addWidget(right);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addLayout(buttons);
  layout->addWidget(progress_);
  layout->addWidget(status_);
  layout->addWidget(results, 1);
}

void StudiesWindow::setScenario(const QString& path) {
  scenario_->setText(path);
}
void StudiesWindow::setSeeds(const QString& seeds) {
  seeds_->setText(seeds);
}
void StudiesWindow::setGrid(const QString& lines) {
  grid_->setPlainText(lines);
}
void StudiesWindow::setCompare(const QString& path) {
  compare_->setText(path);
}
void StudiesWindow::setOutput(const QString& dir) {
  out_->setText(dir);
}
QString StudiesWindow::summaryText() const {
  return summary_->toPlainText();
}
int StudiesWindow::plotCount() const {
  return plots_->count();
}
QString StudiesWindow::status() const {
  return status_->text();
}

bool StudiesWindow::run() {
  if (running_) {
    return false;
  }
  study::StudyOptions o;
  try {
    if (scenario_->text().isEmpty() || out_->text().isEmpty()) {
      throw InvalidArgument("choose a scenario and an output folder");
    }
    o.scenario_path = scenario_->text().toStdString();
    if (!compare_->text().isEmpty()) o.compare_path = compare_->text().toStdString();
    o.seeds = study::parseSeeds(seeds_->text().trimmed().toStdString());
    for (const QString& line : grid_->toPlainText().split('\n', Qt::SkipEmptyParts)) {
      o.grid.push_back(study::parseSet(line.trimmed().toStdString()));
    }
  } catch (const std::exception& e) {
    status_->setText(QString("Cannot run: %1").arg(e.what()));
    return false;
  }
  o.jobs = static_cast<unsigned>(jobs_->value());
  o.out_dir = out_->text().toStdString();
  o.resume = std::filesystem::exists(std::filesystem::path(o.out_dir) / "study.json");
  o.progress = false;
  o.interrupt = &interrupt_;
  o.on_progress = [this](std::size_t done, std::size_t total) {
    done_ = done;
    total_ = total;
  };
  if (worker_.joinable()) worker_.join();
  interrupt_ = false;
  done_ = 0;
  total_ = 0;
  error_ = std::make_shared<std::string>();
  running_ = true;
  run_->setEnabled(false);
  stop_->setEnabled(true);
  status_->setText("Running...");
  auto error = error_;
  worker_ = std::thread([this, o, error]() {
    try {
      study::runStudy(o);
    } catch (const std::exception& e) {
      *error = e.what();
    }
    running_ = false;
  });
  return true;
}

void StudiesWindow::stop() {
  interrupt_ = true;
}

void StudiesWindow::poll() {
  if (running_) {
    progress_->setMaximum(static_cast<int>(std::max<std::size_t>(1, total_.load())));
    progress_->setValue(static_cast<int>(done_.load()));
    return;
  }
  if (!worker_.joinable()) {
    return;
  }
  worker_.join();
  run_->setEnabled(true);
  stop_->setEnabled(false);
  if (!error_->empty()) {
    status_->setText(QString("The study failed: %1").arg(QString::fromStdString(*error_)));
    return;
  }
  openStudy(out_->text());
  if (interrupt_) {
    status_->setText(status_->text() + " Stopped: run again to finish (finished runs are kept).");
  }
}

bool StudiesWindow::openStudy(const QString& dir) {
  const std::filesystem::path summary = std::filesystem::path(dir.toStdString()) / "summary.json";
  if (!std::filesystem::exists(summary)) {
    status_->setText(QString("%1 holds no study (no summary.json)").arg(dir));
    return false;
  }
  std::ifstream in(summary);
  std::stringstream text;
  text << in.rdbuf();
  const auto j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded()) {
    status_->setText(QString("%1: summary.json is not JSON").arg(dir));
    return false;
  }
  summary_->setMarkdown(QString::fromStdString(study::summaryMarkdown(j)));
  finished_dir_ = dir;
  plots_->clear();
  QDirIterator it(dir + "/plots", {"*.png"}, QDir::Files, QDirIterator::Subdirectories);
  QStringList found;
  while (it.hasNext()) {
    found << QDir(dir + "/plots").relativeFilePath(it.next());
  }
  found.sort();
  plots_->addItems(found);
  status_->setText(QString("Study in %1: %2 plots.").arg(dir).arg(found.size()));
  return true;
}

void StudiesWindow::showPlot(const QString& path) {
  const QPixmap p(path);
  plot_->setPixmap(p.scaled(plot_->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation));
}

}  // namespace morepucks::gui

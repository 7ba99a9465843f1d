// SPDX-License-Identifier: GPL-3.0-or-later
// The Studies window: choose a scenario, seeds, a grid and an optional comparison, run the study
// (morepucks::study::runStudy on a thread of its own) with progress, look at its summary tables and
// plots, or open an existing study folder. Computes nothing itself.
#pragma once

#include <QWidget>
#include <atomic>
#include <memory>
#include <thread>

class QLabel;
class QLineEdit;
class QListWidget;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTextBrowser;

namespace morepucks::gui {

class StudiesWindow : public QWidget {
  Q_OBJECT

 public:
  explicit StudiesWindow(QWidget* parent = nullptr);
  ~StudiesWindow() override;

  // The form, for tests and for callers that prefill it.
  void setScenario(const QString& path);
  void setSeeds(const QString& seeds);
  void setGrid(const QString& lines);  ///< one POINTER=[values] per line
  void setCompare(const QString& path);
  void setOutput(const QString& dir);
  /// Starts the study in the background; false (and a message) when the form is not valid.
  bool run();
  /// Asks a running study to stop after the runs in progress.
  void stop();
  bool running() const { return running_.load(); }
  /// Shows the study in `dir` (its summary and plots). false when it holds no study.
  bool openStudy(const QString& dir);
  QString summaryText() const;
  int plotCount() const;
  QString status() const;

 private:
  void build();
  void poll();
  void showPlot(const QString& path);

  QLineEdit* scenario_ = nullptr;
  QLineEdit* seeds_ = nullptr;
  QPlainTextEdit* grid_ = nullptr;
  QLineEdit* compare_ = nullptr;
  QLineEdit* out_ = nullptr;
  QSpinBox* jobs_ = nullptr;
  QPushButton* run_ = nullptr;
  QPushButton* stop_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* status_ = nullptr;
  QTextBrowser* summary_ = nullptr;
  QListWidget* plots_ = nullptr;
  QLabel* plot_ = nullptr;

  std::thread worker_;
  std::atomic<bool> running_{false};
  std::atomic<bool> interrupt_{false};
  std::atomic<std::size_t> done_{0};
  std::atomic<std::size_t> total_{0};
  std::shared_ptr<std::string> error_;  // set by the worker before running_ goes false
  QString finished_dir_;
};

}  // namespace morepucks::gui

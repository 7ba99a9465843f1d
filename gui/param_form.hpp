// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <QFormLayout>
#include <QLabel>
#include <QWidget>
#include <map>
#include <optional>
#include <string>

#include "morepucks/control/registry.hpp"

class QLineEdit;

namespace morepucks::gui {

/// A form generated from a controller's declared parameters: one field per parameter with its
/// unit, range and doc as tooltip, validated as the user types.
class ParamForm : public QWidget {
  Q_OBJECT

 public:
  explicit ParamForm(QWidget* parent = nullptr);
  /// Rebuilds the form for `info`, filled with `values` (defaults when missing).
  void setController(const control::ControllerInfo& info, const control::ParamSet* values = nullptr);
  /// The validated values, or nothing (and error() says why) when a field is invalid.
  std::optional<control::ParamSet> values() const;
  QString error() const { return error_; }
  /// Sets a field's text (for tests and scripting). false when no such field.
  bool setFieldText(const std::string& name, const QString& text);

 signals:
  void validityChanged(bool valid);

 private:
  void revalidate();
  control::ControllerInfo info_;
  std::map<std::string, QLineEdit*> fields_;
  QFormLayout* layout_;
  QLabel* error_label_;
  QString error_;
};

}  // namespace morepucks::gui

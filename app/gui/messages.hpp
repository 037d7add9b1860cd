#pragma once
// Message boxes and the overwrite question, in one place so that tests can answer them.
// Boxes are window-modal and non-blocking (QMessageBox::open): the frame loop keeps running
// behind them. A test installs a hook that sees each box once it is shown and dismisses it.
#include <QMessageBox>
#include <QString>

#include <functional>

class QWidget;

namespace vcnav::gui {

using MessageHook = std::function<void(QMessageBox& box)>;
// Test hook: called (on the GUI thread) for every box right after it is shown.
void setMessageHook(MessageHook hook);
// Test hook for confirmOverwrite: returns the answer instead of asking.
void setOverwriteAnswer(std::function<bool(const QString& path)> answer);

// A warning box that does not block; returns the box (deleted when closed).
QMessageBox* showError(QWidget* parent, const QString& title, const QString& text);
QMessageBox* showInfo(QWidget* parent, const QString& title, const QString& text);

// True when path does not exist, or the user agreed to replace it (asked in a modal box).
// File dialogs ask by themselves (QFileDialog's overwrite confirmation); this is for paths
// that did not come from a dialog.
[[nodiscard]] bool confirmOverwrite(QWidget* parent, const QString& path);

} // namespace vcnav::gui

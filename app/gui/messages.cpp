#include "messages.hpp"

#include <QFileInfo>
#include <QTimer>

namespace vcnav::gui {
namespace {
MessageHook& hook() {
    static MessageHook h;
    return h;
}
std::function<bool(const QString&)>& overwriteAnswer() {
    static std::function<bool(const QString&)> a;
    return a;
}

QMessageBox* show(QWidget* parent, QMessageBox::Icon icon, const QString& title, const QString& text) {
    auto* box = new QMessageBox(icon, title, text, QMessageBox::Ok, parent);
    box->setAttribute(Qt::WA_DeleteOnClose);
    box->setObjectName(QStringLiteral("vcnavMessage"));
    box->open();
    if (hook()) {
        MessageHook h = hook();
        QTimer::singleShot(0, box, [box, h] { h(*box); });
    }
    return box;
}
} // namespace

void setMessageHook(MessageHook h) { hook() = std::move(h); }
void setOverwriteAnswer(std::function<bool(const QString&)> a) { overwriteAnswer() = std::move(a); }

QMessageBox* showError(QWidget* parent, const QString& title, const QString& text) {
    return show(parent, QMessageBox::Warning, title, text);
}
QMessageBox* showInfo(QWidget* parent, const QString& title, const QString& text) {
    return show(parent, QMessageBox::Information, title, text);
}

bool confirmOverwrite(QWidget* parent, const QString& path) {
    if (!QFileInfo::exists(path)) return true;
    if (overwriteAnswer()) return overwriteAnswer()(path);
    return QMessageBox::question(parent, QObject::tr("Replace file?"),
                                 QObject::tr("%1 already exists. Replace it?").arg(path),
                                 QMessageBox::Yes | QMessageBox::No, QMessageBox::No) == QMessageBox::Yes;
}

} // namespace vcnav::gui

#include "endo_view.hpp"

#include <QKeyEvent>
#include <QMouseEvent>
#include <QPainter>

#include <cmath>

namespace vcnav::gui {

EndoView::EndoView(QWidget* parent) : QWidget(parent) {
    setFocusPolicy(Qt::StrongFocus);
    setMinimumSize(240, 180);
    setAttribute(Qt::WA_OpaquePaintEvent);
    setObjectName(QStringLiteral("endoView"));
}

void EndoView::setImage(const QImage& image) {
    image_ = image;
    update();
}

void EndoView::setPlaceholder(const QString& text) {
    placeholder_ = text;
    update();
}

QSize EndoView::renderSize() const { return size() * devicePixelRatioF(); }

void EndoView::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.fillRect(rect(), Qt::black);
    if (!image_.isNull()) {
        // Rendered at this view's aspect (maybe at a reduced scale): fill the view.
        p.setRenderHint(QPainter::SmoothPixmapTransform, image_.width() < width());
        p.drawImage(rect(), image_);
    } else if (!placeholder_.isEmpty()) {
        p.setPen(QColor(200, 200, 200));
        p.drawText(rect().adjusted(20, 20, -20, -20), Qt::AlignCenter | Qt::TextWordWrap, placeholder_);
    }
    if (hasFocus()) {
        p.setPen(QPen(QColor(80, 140, 220), 2));
        p.drawRect(rect().adjusted(1, 1, -1, -1));
    }
}

void EndoView::resizeEvent(QResizeEvent*) { emit renderSizeChanged(renderSize()); }

void EndoView::mousePressEvent(QMouseEvent* e) {
    setFocus();
    last_ = e->pos();
}

void EndoView::mouseMoveEvent(QMouseEvent* e) {
    if (!(e->buttons() & Qt::LeftButton)) return;
    // One pixel of drag turns by one pixel's angle, so the wall follows the mouse.
    const double perPixel = 2.0 * std::tan(fovDeg_ * M_PI / 360.0) / std::max(1, height());
    const QPoint d = e->pos() - last_;
    last_ = e->pos();
    emit look(std::atan(d.x() * perPixel), std::atan(-d.y() * perPixel));
}

void EndoView::keyPressEvent(QKeyEvent* e) {
    switch (e->key()) {
    case Qt::Key_W: case Qt::Key_S: case Qt::Key_A: case Qt::Key_D:
    case Qt::Key_Up: case Qt::Key_Down: case Qt::Key_Left: case Qt::Key_Right:
        if (!e->isAutoRepeat()) {
            keys_.insert(e->key());
            emitHeld();
        }
        return;
    default: QWidget::keyPressEvent(e);
    }
}

void EndoView::keyReleaseEvent(QKeyEvent* e) {
    if (e->isAutoRepeat()) return;
    if (keys_.remove(e->key())) emitHeld();
    else QWidget::keyReleaseEvent(e);
}

void EndoView::focusOutEvent(QFocusEvent* e) {
    keys_.clear(); // a key released elsewhere must not keep us flying
    emitHeld();
    QWidget::focusOutEvent(e);
}

void EndoView::emitHeld() {
    const double fwd = (keys_.contains(Qt::Key_W) || keys_.contains(Qt::Key_Up) ? 1.0 : 0.0) -
                       (keys_.contains(Qt::Key_S) || keys_.contains(Qt::Key_Down) ? 1.0 : 0.0);
    const double turn = (keys_.contains(Qt::Key_D) || keys_.contains(Qt::Key_Right) ? 1.0 : 0.0) -
                        (keys_.contains(Qt::Key_A) || keys_.contains(Qt::Key_Left) ? 1.0 : 0.0);
    emit held(fwd, turn);
}

} // namespace vcnav::gui

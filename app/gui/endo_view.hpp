#pragma once
// The endoluminal view: shows the latest frame, turns mouse drags into looking around and held
// keys into flying. Thin: the flight itself is FlightController's.
#include <QImage>
#include <QSet>
#include <QWidget>

namespace vcnav::gui {

class EndoView final : public QWidget {
    Q_OBJECT
public:
    explicit EndoView(QWidget* parent = nullptr);
    void setImage(const QImage& image);
    void setPlaceholder(const QString& text);
    [[nodiscard]] QSize renderSize() const; // device pixels
    void setFovDeg(double fov) { fovDeg_ = fov; }

signals:
    void renderSizeChanged(QSize devicePixels);
    void look(double yawRad, double pitchRad);
    void held(double forward, double turn);

protected:
    void paintEvent(QPaintEvent*) override;
    void resizeEvent(QResizeEvent*) override;
    void mousePressEvent(QMouseEvent* e) override;
    void mouseMoveEvent(QMouseEvent* e) override;
    void keyPressEvent(QKeyEvent* e) override;
    void keyReleaseEvent(QKeyEvent* e) override;
    void focusOutEvent(QFocusEvent* e) override;

private:
    void emitHeld();
    QImage image_;
    QString placeholder_;
    QPoint last_;
    QSet<int> keys_;
    double fovDeg_ = 90.0;
};

} // namespace vcnav::gui

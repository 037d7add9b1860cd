#include "vcnav/camera/flight_camera.hpp"

#include "vcnav/camera/orientation.hpp"
#include "vcnav/engine/errors.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace vcnav::camera {

const char* toString(AutopilotState s) {
    switch (s) {
    case AutopilotState::Off: return "off";
    case AutopilotState::Flying: return "flying";
    case AutopilotState::Arrived: return "arrived";
    case AutopilotState::Blocked: return "blocked";
    }
    return "unknown";
}
const char* toString(Direction d) { return d == Direction::Antegrade ? "antegrade" : "retrograde"; }

namespace {
double clampInput(double v) { return std::isfinite(v) ? std::clamp(v, -1.0, 1.0) : 0.0; }
bool finite(glm::dvec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
glm::dvec3 capLength(glm::dvec3 v, double cap) {
    const double l = glm::length(v);
    return l > cap ? v * (cap / l) : v;
}
glm::dvec3 unitOr(glm::dvec3 v, glm::dvec3 fallback) {
    const double l = glm::length(v);
    return (l > 1e-12 && std::isfinite(l)) ? v / l : fallback;
}
} // namespace

FlightCamera::FlightCamera(const ClearanceField& field, const Path& centerline, CameraPose start, CameraParams params)
    : field_(&field), params_(params) {
    if (!(params_.fixedDt > 0.0) || !std::isfinite(params_.fixedDt) || params_.maxStepsPerUpdate < 1 ||
        !(params_.mass > 0.0) || !(params_.inertia > 0.0) || params_.maxSubsteps < 1 || !(params_.maxSpeed > 0.0))
        throw InputError("camera parameters out of range");
    if (!centerline.frames.empty()) track_.emplace(centerline, field);
    stats_.minCertified = stats_.minCertifiedVoxels = std::numeric_limits<double>::infinity();
    place(start);
}

void FlightCamera::noteClearance() {
    stats_.minCertified = std::min(stats_.minCertified, field_->certified(position_));
    stats_.minCertifiedVoxels = std::min(stats_.minCertifiedVoxels, field_->certifiedVoxels(position_));
}

void FlightCamera::resetMotion() {
    velocity_ = angular_ = glm::dvec3(0.0);
    lookYaw_ = lookPitch_ = lookYawRate_ = lookPitchRate_ = 0.0;
}

FlightCamera::Placement FlightCamera::place(CameraPose pose) {
    Placement pl;
    if (!finite(pose.eye)) throw InputError("camera start position is not finite");
    glm::dvec3 eye = pose.eye;
    if (!field_->valid(eye)) {
        glm::dvec3 moved;
        if (!field_->nearestValid(eye, &moved)) {
            std::ostringstream s;
            s << "no place in the lumen is wide enough for a clearance of " << field_->required() / field_->voxelWidth()
              << " voxel widths (" << field_->required() << " mm";
            if (field_->requiredMin() < field_->required())
                s << " where the voxels are widest, " << field_->requiredMin() << " mm where they are narrowest";
            s << ")";
            throw InputError(s.str());
        }
        pl.moved = true;
        pl.distance = glm::length(moved - eye);
        eye = moved;
    }
    position_ = eye;
    orientation_ = orientationOf(pose);
    resetMotion();
    noteClearance();
    // Moved elsewhere after a stop: the stop (and continueInNextSegment's offer) no longer holds.
    if (state_ != AutopilotState::Flying) stop_ = StopInfo{};
    if (onSubstep) onSubstep(position_);
    return pl;
}

void FlightCamera::setSpeed(double speed) {
    if (!(speed > 0.0) || !std::isfinite(speed)) throw InputError("autopilot speed must be a positive number");
    speed_ = std::min(speed, params_.maxSpeed);
}

void FlightCamera::startAutopilot(Direction direction, double speed) {
    if (!track_) throw InputError("the autopilot needs a centerline");
    if (track_->runs().empty())
        throw InputError("the lumen is nowhere along the centerline wide enough for the clearance");
    setSpeed(speed);
    direction_ = direction;
    run_ = track_->nearestRun(position_);
    const auto& r = track_->runs()[run_];
    sigma_ = track_->project(position_, r.first, r.last);
    mode_ = Mode::Autopilot;
    state_ = AutopilotState::Flying;
    stop_ = StopInfo{};
    progressMark_ = sigma_;
    progressTime_ = time_;
}

CameraPose FlightCamera::startPose(Direction direction) const {
    if (!track_) throw InputError("the autopilot needs a centerline");
    if (track_->runs().empty())
        throw InputError("the lumen is nowhere along the centerline wide enough for the clearance");
    const auto& r = direction == Direction::Antegrade ? track_->runs().front() : track_->runs().back();
    const std::size_t i = direction == Direction::Antegrade ? r.first : r.last;
    const double sgn = direction == Direction::Antegrade ? 1.0 : -1.0;
    CameraPose p;
    p.eye = track_->point(i);
    p.forward = track_->tangentAt(track_->arclength(i)) * sgn;
    p.up = params_.referenceUp;
    return p.orthonormalized();
}

void FlightCamera::startAutopilotFromEnd(Direction direction, double speed) {
    place(startPose(direction));
    startAutopilot(direction, speed);
}

void FlightCamera::turn(double yawLeftRad, double pitchUpRad) {
    if (!std::isfinite(yawLeftRad) || !std::isfinite(pitchUpRad)) return;
    const glm::dvec3 F = forwardOf(orientation_), U = upOf(orientation_);
    const glm::dvec3 R = glm::cross(F, U);
    orientation_ = normalizedRotation(rotationFromVector(U * yawLeftRad + R * pitchUpRad) * orientation_);
}

void FlightCamera::setManual() {
    mode_ = Mode::Manual;
    state_ = AutopilotState::Off;
}

bool FlightCamera::canContinueInNextSegment() const {
    if (!track_ || track_->runs().empty()) return false;
    // Off: the stop handed to the user, who is still in the segment it blocked (a manual flight
    // cannot leave it but by place(), which forgets the stop).
    const bool blocked = state_ == AutopilotState::Blocked ||
                         (state_ == AutopilotState::Off && stop_.state == AutopilotState::Blocked &&
                          track_->nearestRun(position_) == run_);
    const bool ante = direction_ == Direction::Antegrade;
    return blocked && (ante ? run_ + 1 < track_->runs().size() : run_ > 0);
}

bool FlightCamera::continueInNextSegment() {
    if (!canContinueInNextSegment()) return false;
    const bool ante = direction_ == Direction::Antegrade;
    const std::size_t next = ante ? run_ + 1 : run_ - 1;
    const auto& r = track_->runs()[next];
    const std::size_t i = ante ? r.first : r.last;
    CameraPose p;
    p.eye = track_->point(i);
    p.forward = track_->tangentAt(track_->arclength(i)) * (ante ? 1.0 : -1.0);
    // Keep the roll the reader had: the new up is the old one, re-orthogonalised.
    p.up = upOf(orientation_);
    place(p);
    run_ = next;
    sigma_ = track_->arclength(i);
    mode_ = Mode::Autopilot;
    state_ = AutopilotState::Flying;
    stop_ = StopInfo{};
    progressMark_ = sigma_;
    progressTime_ = time_;
    return true;
}

void FlightCamera::finishRun(AutopilotState state) {
    state_ = state;
    stop_ = StopInfo{};
    stop_.state = state;
    stop_.eye = position_;
    stop_.arclength = sigma_;
    const bool ante = direction_ == Direction::Antegrade;
    const auto& runs = track_->runs();
    const auto& r = runs[run_];
    const bool atTrackEnd = ante ? r.last + 1 >= track_->size() : r.first == 0;
    const bool nearRunEnd =
        std::abs(track_->arclength(ante ? r.last : r.first) - sigma_) < 3.0 * field_->voxelWidth();
    if (state == AutopilotState::Arrived && !(atTrackEnd && nearRunEnd)) state_ = stop_.state = AutopilotState::Blocked;
    std::ostringstream s;
    s.precision(1);
    s << std::fixed;
    if (stop_.state == AutopilotState::Arrived) {
        s << "arrived at the " << (ante ? "end" : "start") << " of the centerline at (" << position_.x << ", "
          << position_.y << ", " << position_.z << ") mm";
    } else {
        const std::size_t ahead = nearRunEnd ? (ante ? std::min(r.last + 1, track_->size() - 1) : (r.first > 0 ? r.first - 1 : 0))
                                             : track_->indexAt(sigma_);
        stop_.blockedAt = track_->point(ahead);
        stop_.hasNextSegment = ante ? run_ + 1 < runs.size() : run_ > 0;
        s << "stopped at (" << position_.x << ", " << position_.y << ", " << position_.z << ") mm, "
          << sigma_ << " mm along the centerline: ";
        if (nearRunEnd)
            s << "the lumen ahead at (" << stop_.blockedAt.x << ", " << stop_.blockedAt.y << ", " << stop_.blockedAt.z
              << ") mm is too narrow for the " << field_->requiredNear(stop_.blockedAt) << " mm clearance";
        else
            s << "no progress possible within the clearance";
        s << (stop_.hasNextSegment ? "; the next segment can be continued" : "; no further segment");
    }
    stop_.message = s.str();
}

void FlightCamera::autopilotCommand(glm::dvec3* vTarget, glm::dvec3* lookTarget) {
    const CenterlineTrack& t = *track_;
    const auto& r = t.runs()[run_];
    const double sgn = direction_ == Direction::Antegrade ? 1.0 : -1.0;
    const double w = field_->voxelWidth();
    const double sFirst = t.arclength(r.first), sLast = t.arclength(r.last);
    const double ahead = std::max(speed_ * params_.lookAheadSeconds, 2.0 * w);
    // Track the eye's place on the centerline in a window around the last one, so a loop of the
    // colon that passes close by cannot capture it.
    const double window = 2.0 * ahead + 10.0 * w;
    const std::size_t i0 = std::max(r.first, t.indexAt(sigma_ - window));
    const std::size_t i1 = std::min(r.last, t.indexAt(sigma_ + window) + 1);
    sigma_ = t.project(position_, i0, i1);
    const double sEnd = sgn > 0 ? sLast : sFirst;
    const double remaining = (sEnd - sigma_) * sgn;
    // Commanded velocity (the attraction toward the target end): along the centerline's tangent
    // at the set speed, plus a pull across the track back to it, so bends are followed rather
    // than cut. Within speed * lookAheadSeconds of the end the commanded speed shrinks with the
    // remaining distance (tau = lookAheadSeconds); with driveGain >= 4 / tau the approach is
    // critically damped or slower, so the camera settles at the end without overshoot.
    const double tau = params_.lookAheadSeconds;
    const glm::dvec3 tangent = t.tangentAt(std::clamp(sigma_ + sgn * 2.0 * w, sFirst, sLast)) * sgn;
    const double along = std::clamp(remaining / tau, 0.0, speed_);
    glm::dvec3 across = t.pointAt(sigma_) - position_;
    across -= glm::dot(across, tangent) * tangent;
    // The pull is capped at the set speed: at 1 mm/s it outweighed the motion along the track in
    // a bend of the 0.3-scale colon phantom, whose centerline there keeps little more than the
    // clearance, and held the camera against the wall ("no progress possible" at 138 of 780 mm;
    // tests/cli/fly.sh). Uncapped it is at most 2 * offset / tau, so at speeds where the camera
    // stays near the track (offsets of a few voxels) the cap changes nothing.
    *vTarget = capLength(tangent * along + capLength(across / (0.5 * tau), speed_), params_.maxSpeed);
    const glm::dvec3 view = t.pointAt(std::clamp(sigma_ + sgn * std::max(ahead, 6.0 * w), sFirst, sLast)) - position_;
    *lookTarget = glm::length(view) > 2.0 * w ? glm::normalize(view) : t.tangentAt(sigma_) * sgn;

    if ((sigma_ - progressMark_) * sgn > 0.05 * w) {
        progressMark_ = sigma_;
        progressTime_ = time_;
    }
    if (remaining < 0.5 * w && glm::length(velocity_) < 0.01 * speed_ + 0.01 * w)
        finishRun(AutopilotState::Arrived);
    else if (time_ - progressTime_ > params_.stallSeconds)
        finishRun(AutopilotState::Arrived); // finishRun tells arrival from a block by place
}

int FlightCamera::update(double frameDt, const Controls& controls) {
    if (!(frameDt > 0.0) || !std::isfinite(frameDt)) return 0;
    accumulator_ += frameDt;
    const double h = params_.fixedDt;
    long long n = static_cast<long long>(std::floor(accumulator_ / h));
    if (n > params_.maxStepsPerUpdate) {
        stats_.droppedTime += static_cast<double>(n - params_.maxStepsPerUpdate) * h;
        accumulator_ -= static_cast<double>(n - params_.maxStepsPerUpdate) * h;
        n = params_.maxStepsPerUpdate;
    }
    for (long long i = 0; i < n; ++i) {
        step(controls);
        accumulator_ -= h;
    }
    accumulator_ = std::max(accumulator_, 0.0);
    return static_cast<int>(n);
}

void FlightCamera::move(glm::dvec3 d) {
    // Short steps near contact: both ends are certified >= keptAt, so anywhere between them the
    // distance is >= keptAt(end) - L * escape / 2 > requiredAt there, because escape is below
    // the smallest margin (keptAt - the requirement of any point within h: ClearanceField)
    // divided by kTrilinearLipschitz / 2, and below h. Without them a camera resting at the
    // kept clearance could never move again (safeStep is 0 in every direction there).
    const double margin = field_->marginMin();
    const double escape =
        std::min(0.95 * margin * 2.0 / ClearanceField::kTrilinearLipschitz * 0.5, 0.9 * field_->nearRadius());
    bool projected = false;
    const long long substepsBefore = stats_.substeps;
    for (int it = 0; it < params_.maxSubsteps; ++it) {
        const double len = glm::length(d);
        if (!(len > 0.0)) return;
        const double allowed = field_->safeStep(position_);
        double stepLen;
        if (allowed >= len || allowed > escape) {
            stepLen = std::min(len, allowed);
        } else {
            // In contact: drop the part of the motion (and of the velocity) going into the wall,
            // then creep along it in checked steps.
            if (!projected) {
                projected = true;
                const glm::dvec3 n = unitOr(field_->gradient(position_), glm::dvec3(0.0));
                ++stats_.contacts;
                const double dn = glm::dot(d, n);
                if (dn < 0) d -= dn * n;
                const double vn = glm::dot(velocity_, n);
                if (vn < 0) velocity_ -= vn * n;
                continue;
            }
            if (!(escape > 0.0)) return;
            stepLen = std::min(len, escape);
        }
        const glm::dvec3 next = position_ + d * (stepLen / len);
        // Never accept a place the field does not certify (also the safety net against rounding).
        if (!field_->valid(next)) {
            if (it > 0 && stats_.substeps > substepsBefore) return;
            // Wedged: even sliding loses clearance (a concave spot of the wall). Step off the wall
            // up the distance gradient instead (clearance grows to first order), in checked short
            // steps, and drop the velocity that pushed into the wall: no energy piles up there.
            const glm::dvec3 n = unitOr(field_->gradient(position_), glm::dvec3(0.0));
            for (int k = 0; k < 4 && escape > 0.0; ++k) {
                const glm::dvec3 off = position_ + n * escape;
                if (!field_->valid(off)) break;
                position_ = off;
                stats_.distanceFlown += escape;
                ++stats_.substeps;
                noteClearance();
                if (onSubstep) onSubstep(position_);
            }
            velocity_ = glm::dvec3(0.0);
            return;
        }
        stats_.distanceFlown += stepLen;
        position_ = next;
        ++stats_.substeps;
        noteClearance();
        if (onSubstep) onSubstep(position_);
        if (stepLen >= len) return;
        d *= (1.0 - stepLen / len);
    }
}

void FlightCamera::step(const Controls& in) {
    const double h = params_.fixedDt;
    const double w = field_->voxelWidth();
    const glm::dvec3 push = finite(in.push) ? capLength(in.push, 10.0 * params_.repulsionAccel) : glm::dvec3(0.0);
    const glm::dvec3 F = forwardOf(orientation_), U = upOf(orientation_);

    glm::dvec3 vTarget(0.0), lookTarget = F;
    if (mode_ == Mode::Autopilot && state_ == AutopilotState::Flying) autopilotCommand(&vTarget, &lookTarget);
    if (mode_ == Mode::Manual) vTarget = clampInput(in.thrust) * params_.manualSpeed * F;

    // Wall repulsion (Hong et al.'s repulsive potential from the distance field), fading out
    // repulsionRange beyond the kept clearance. On autopilot only its part across the track acts,
    // so it centres the camera without holding it back from the end of a run.
    glm::dvec3 accel = push;
    const double free = field_->certified(position_) - field_->keptAt(position_);
    const double range = params_.repulsionRangeVoxels * w;
    if (free < range) {
        const double f = 1.0 - std::max(free, 0.0) / range;
        glm::dvec3 rep = unitOr(field_->gradient(position_), glm::dvec3(0.0)) * (params_.repulsionAccel * f * f);
        if (mode_ == Mode::Autopilot && track_) {
            const glm::dvec3 tan = track_->tangentAt(sigma_);
            rep -= glm::dot(rep, tan) * tan;
        }
        accel += rep;
    }
    // Implicit Euler in the velocity: v' = v + h (accel + g (vTarget - v') - c v').
    const double g = params_.driveGain, c = params_.damping;
    glm::dvec3 v = (velocity_ + h * (accel + g * vTarget)) / (1.0 + h * (g + c));
    v = capLength(v, params_.maxSpeed);
    if (!finite(v)) v = glm::dvec3(0.0);
    velocity_ = v;
    move(velocity_ * h);

    // Orientation. Roll: pull up toward the projection of the reference up, weighted by how well
    // defined that projection is (1 - (F.ref)^2); near the singularity only parallel transport.
    const glm::dvec3 ref = unitOr(params_.referenceUp, glm::dvec3(0, -1, 0));
    glm::dvec3 rollErr(0.0);
    {
        const glm::dvec3 proj = ref - glm::dot(ref, F) * F;
        const double l2 = glm::dot(proj, proj);
        if (l2 > 1e-12) {
            const glm::dvec3 u = proj / std::sqrt(l2);
            const double angle = std::atan2(glm::dot(F, glm::cross(U, u)), glm::dot(U, u));
            rollErr = F * (angle * l2);
        }
    }
    const double w0 = params_.turnRate;
    glm::dvec3 om;
    if (mode_ == Mode::Autopilot) {
        // Critically damped spring toward the travel direction, implicit: stable for any h.
        const glm::dvec3 e = rotationBetween(F, lookTarget, U) + rollErr;
        om = (angular_ + h * w0 * w0 * e) / (1.0 + 2.0 * h * w0 + h * h * w0 * w0);
    } else {
        const glm::dvec3 R = glm::cross(F, U);
        const glm::dvec3 target = params_.manualTurnSpeed * (clampInput(in.yaw) * U + clampInput(in.pitch) * R) +
                                  w0 * rollErr;
        const double gr = 2.0 * w0;
        om = (angular_ + h * gr * target) / (1.0 + h * gr);
    }
    om = capLength(om, params_.maxAngularSpeed);
    if (!finite(om)) om = glm::dvec3(0.0);
    angular_ = om;
    orientation_ = normalizedRotation(rotationFromVector(angular_ * h) * orientation_);

    // Look offset: held input turns the view; released, it swings back (critically damped).
    auto look = [&](double input, double& angle, double& rate, double limit) {
        const double x = clampInput(input);
        if (x != 0.0) {
            rate = x * params_.lookSpeed;
            angle = std::clamp(angle + h * rate, -limit, limit);
        } else if (in.returnLook) {
            const double lw = params_.lookReturnRate;
            rate = (rate - h * lw * lw * angle) / (1.0 + 2.0 * h * lw + h * h * lw * lw);
            angle += h * rate;
        } else {
            rate = 0.0;
        }
    };
    look(in.lookYaw, lookYaw_, lookYawRate_, 3.0);
    look(in.lookPitch, lookPitch_, lookPitchRate_, 1.4);

    time_ += h;
    ++stats_.steps;
}

CameraPose FlightCamera::bodyPose() const { return poseOf(position_, orientation_); }

CameraPose FlightCamera::pose() const {
    const glm::dquat yaw = rotationFromVector(glm::dvec3(0, lookYaw_, 0));
    const glm::dquat pitch = rotationFromVector(glm::dvec3(-lookPitch_, 0, 0));
    return poseOf(position_, normalizedRotation(orientation_ * yaw * pitch));
}

double FlightCamera::kineticEnergy() const {
    return 0.5 * params_.mass * glm::dot(velocity_, velocity_) + 0.5 * params_.inertia * glm::dot(angular_, angular_);
}

} // namespace vcnav::camera

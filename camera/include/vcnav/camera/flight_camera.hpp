#pragma once
// The physically based camera (issue 6): a rigid body (position, velocity, unit quaternion,
// angular velocity, mass, inertia, damping) moved by forces in the spirit of the potential-field
// navigation of Hong et al., "Virtual Voyage" (SIGGRAPH 1997): an attraction toward the target
// end along the lumen (a commanded velocity along the centerline's tangent, with a pull back onto
// it), a repulsion from the wall (the gradient of the navigation distance field), the user's
// steering, and damping.
//
// The hard rule - the eye never comes closer than two voxel widths to the wall - is a
// constraint enforced inside every physics step by conservative advancement: a step's motion
// is split into sub-steps none of which is longer than ClearanceField::safeStep at its start
// (which bounds how fast the clearance can fall), and motion into the wall is projected onto
// the wall's tangent plane. So the rule holds on the whole trajectory, not only at the ends of
// steps, for any input and any time step.
//
// Physics runs at a fixed step (params.fixedDt) fed by an accumulator, independent of the frame
// rate; the step uses no threads, no clock and no randomness, so equal inputs give bitwise
// equal trajectories. Velocities are integrated implicitly (unconditionally stable) and capped.
//
// Ownership: the camera borrows the ClearanceField; it must outlive the camera.
#include "vcnav/camera/centerline_track.hpp"
#include "vcnav/camera/clearance.hpp"
#include "vcnav/engine/path.hpp"

#include <functional>
#include <glm/gtc/quaternion.hpp>
#include <optional>
#include <string>

namespace vcnav::camera {

struct CameraParams {
    double fixedDt = 1.0 / 120.0; // s, the physics step
    int maxStepsPerUpdate = 240;  // a longer frame time is dropped (counted in droppedTime)
    double mass = 1.0;            // kg (forces below are per unit mass: mm/s^2)
    double inertia = 1.0;         // kg mm^2, spherical
    double driveGain = 8.0;       // 1/s: how fast velocity follows the commanded velocity
    double damping = 0.5;         // 1/s: linear drag
    double maxSpeed = 150.0;      // mm/s, hard cap
    double repulsionAccel = 120.0;   // mm/s^2 at the kept clearance
    double repulsionRangeVoxels = 3.0; // repulsion fades to 0 this far beyond the clearance
    double turnRate = 4.0;        // rad/s: natural frequency of the critically damped turn
    double maxAngularSpeed = 6.0; // rad/s, hard cap
    double manualSpeed = 30.0;    // mm/s at full thrust
    double manualTurnSpeed = 1.2; // rad/s at full turn input
    double lookSpeed = 1.5;       // rad/s at full look input
    double lookReturnRate = 3.0;  // rad/s: natural frequency of the look's return
    double lookAheadSeconds = 0.6; // autopilot: braking time constant at the end of a run; the view
                                   // aims speed * this (>= 6 voxels) ahead on the centerline
    double stallSeconds = 1.0;    // autopilot: no progress for this long = stopped
    int maxSubsteps = 64;         // conservative-advancement sub-steps per physics step
    // Fixed reference for "up" (world). The view's roll is pulled toward the projection of it,
    // with a weight that fades where forward nears it; there the up is parallel transported.
    // So the same forward gives the same up on every pass of a loop: no drift, no roll.
    glm::dvec3 referenceUp{0.0, -1.0, 0.0}; // LPS: -y is anterior
};

// What the user holds during an update. Values are clamped to [-1, 1]; NaN counts as 0.
struct Controls {
    double thrust = 0.0;  // manual: forward (+) / back (-)
    double yaw = 0.0;     // manual: turn left (+) / right (-), about the up axis
    double pitch = 0.0;   // manual: turn up (+) / down (-)
    double lookYaw = 0.0;   // both modes: look around without changing the travel direction
    double lookPitch = 0.0;
    bool returnLook = true; // when no look input, the view swings back to the travel direction
    glm::dvec3 push{0.0};   // extra steering acceleration (world, mm/s^2), e.g. a nudge
};

enum class Mode { Manual, Autopilot };
enum class Direction { Antegrade, Retrograde }; // along / against the centerline's order
enum class AutopilotState { Off, Flying, Arrived, Blocked };

struct StopInfo {
    AutopilotState state = AutopilotState::Off;
    glm::dvec3 eye{0.0};      // where the camera came to rest
    double arclength = 0.0;   // of that place along the centerline (mm)
    glm::dvec3 blockedAt{0.0}; // Blocked: the first place ahead that is too narrow (or the gap)
    bool hasNextSegment = false; // Blocked: continueInNextSegment() can go on
    std::string message;      // one line for the user
};

struct CameraStats {
    long long steps = 0;
    long long substeps = 0;
    long long contacts = 0;     // sub-steps that had to project motion off the wall
    double droppedTime = 0.0;   // s of frame time beyond maxStepsPerUpdate
    double minCertified = 0.0;  // smallest certified clearance at any accepted position (mm)
    // ... and in voxel widths at that position (ClearanceField::certifiedVoxels; the same ratio
    // to the grid's one width unless it is rectilinear)
    double minCertifiedVoxels = 0.0;
    double distanceFlown = 0.0; // mm, along the trajectory
};

class FlightCamera {
public:
    // The start pose is placed with place() (see there). The centerline may be empty (manual
    // flight only); the autopilot needs one.
    FlightCamera(const ClearanceField& field, const Path& centerline, CameraPose start, CameraParams params = {});

    struct Placement {
        bool moved = false;
        double distance = 0.0; // mm the eye was moved
    };
    // Puts the camera at `pose`; if the eye is inside the wall or too close, it goes to the
    // nearest valid voxel centre instead (InputError if the volume has none). Stops motion.
    Placement place(CameraPose pose);

    // Autopilot from the current place, toward the centerline's end (antegrade) or start.
    // speed in mm/s (clamped to (0, maxSpeed]). InputError without a centerline.
    void startAutopilot(Direction direction, double speed);
    // Places the camera at the start of the first (antegrade) or last (retrograde) passable run
    // of the centerline, facing along it, and starts the autopilot.
    void startAutopilotFromEnd(Direction direction, double speed);
    void setSpeed(double speed);
    // Hands control to the user; the motion carries on from the current state (no jump).
    void setManual();
    // After a Blocked stop (also when setManual came after it, as the GUI's stop does, while the
    // eye is still in the blocked run and neither an autopilot start nor place() came since):
    // jump to the start of the next passable run in the travel direction and fly on. False
    // (nothing changes) if there is none.
    bool continueInNextSegment();
    // Would continueInNextSegment go on now?
    [[nodiscard]] bool canContinueInNextSegment() const;

    // Turns the travel frame at once by angles (a mouse drag, not a force): left (+) about up,
    // up (+) about right. The eye does not move, so the clearance is unaffected.
    void turn(double yawLeftRad, double pitchUpRad);
    // Where startAutopilotFromEnd would put the camera (InputError without a passable run).
    [[nodiscard]] CameraPose startPose(Direction direction) const;

    // Advances by a frame time: fixed steps from the accumulator. Returns the steps taken.
    int update(double frameDt, const Controls& controls);
    // One fixed physics step.
    void step(const Controls& controls);

    [[nodiscard]] CameraPose pose() const;     // the view (with the look offset)
    [[nodiscard]] CameraPose bodyPose() const; // the travel frame (no look offset)
    [[nodiscard]] const glm::dvec3& eye() const { return position_; }
    [[nodiscard]] const glm::dvec3& velocity() const { return velocity_; }
    [[nodiscard]] const glm::dvec3& angularVelocity() const { return angular_; }
    [[nodiscard]] const glm::dquat& orientation() const { return orientation_; }
    [[nodiscard]] double time() const { return time_; } // simulated seconds
    [[nodiscard]] Mode mode() const { return mode_; }
    [[nodiscard]] AutopilotState autopilotState() const { return state_; }
    [[nodiscard]] const StopInfo& stop() const { return stop_; }
    [[nodiscard]] const CameraStats& stats() const { return stats_; }
    [[nodiscard]] const CameraParams& params() const { return params_; }
    [[nodiscard]] const ClearanceField& field() const { return *field_; }
    [[nodiscard]] const CenterlineTrack* track() const { return track_ ? &*track_ : nullptr; }
    // Arclength of the eye's projection on the centerline (autopilot), 0 without one.
    [[nodiscard]] double trackPosition() const { return sigma_; }
    // Kinetic energy (translational + rotational), for tests.
    [[nodiscard]] double kineticEnergy() const;

    // Called with every accepted eye position (after each sub-step): a test hook.
    std::function<void(const glm::dvec3&)> onSubstep;

private:
    void move(glm::dvec3 displacement);
    void autopilotCommand(glm::dvec3* vTarget, glm::dvec3* lookTarget);
    void finishRun(AutopilotState state);
    void resetMotion();
    void noteClearance(); // stats_'s smallest clearances, at position_

    const ClearanceField* field_;
    std::optional<CenterlineTrack> track_;
    CameraParams params_;
    glm::dvec3 position_{0.0}, velocity_{0.0}, angular_{0.0};
    glm::dquat orientation_{1, 0, 0, 0};
    double lookYaw_ = 0.0, lookPitch_ = 0.0, lookYawRate_ = 0.0, lookPitchRate_ = 0.0;
    double time_ = 0.0, accumulator_ = 0.0;
    Mode mode_ = Mode::Manual;
    Direction direction_ = Direction::Antegrade;
    AutopilotState state_ = AutopilotState::Off;
    double speed_ = 20.0;
    std::size_t run_ = 0;
    double sigma_ = 0.0;
    double progressMark_ = 0.0, progressTime_ = 0.0;
    StopInfo stop_;
    CameraStats stats_;
};

[[nodiscard]] const char* toString(AutopilotState s);
[[nodiscard]] const char* toString(Direction d);

} // namespace vcnav::camera

// Rigid transforms and the paper's instruction frame.
//
// Monogram names: X_WG is the pose of frame G in frame W, p_WO the
// position of point O in W. The world frame W is the robot's WAIST frame: x forward towards the
// worker, y to the robot's left, z up. Quaternions are stored as Eigen::Quaterniond; JSON and
// prompts write them as (qx, qy, qz, qw), MuJoCo as (w, x, y, z).
//
// Units: m, rad. Plain value types and pure functions: thread-safe. A frame that is not a
// rotation (InstructionFrame::FromRows) is a broken invariant (RB_CHECK).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string_view>

namespace replanbench {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;
using Pose = Eigen::Isometry3d;

Pose MakePose(const Vec3& p, const Quat& q);
// From MuJoCo's (w, x, y, z).
Quat QuatFromWxyz(const double* wxyz);
void QuatToWxyz(const Quat& q, double* wxyz);
// Angle between two orientations, rad, in [0, pi].
double AngleBetween(const Quat& a, const Quat& b);

// The paper's instruction frame I (Figure 3's background information): Left = +x, Right = -x,
// Up = +y, Down = -y, Front = -z, Back = +z. The paper reads directions "relative to the
// robot's coordinate frame" (its qualitative analysis), so Left is the robot's left.
//
// R_IW (rows are the I axes written in W):
//   x_I = +y_W   (the robot's left)
//   y_I = +z_W   (up)
//   z_I = +x_W   (completes a right-handed frame: Back = towards the worker)
// Front/Back follow from right-handedness; the paper's instructions use only left/right/up/down.
// This mapping is the one fixed transform between the frames; a configuration may override it
// (InstructionFrame::FromRows) and the judge and the prompt always use the same object.
class InstructionFrame {
 public:
  InstructionFrame();
  static InstructionFrame FromRows(const std::array<Vec3, 3>& rows_in_world);

  // Vector and point maps. Points are expressed relative to the WAIST origin.
  Vec3 ToInstruction(const Vec3& v_W) const { return R_IW_ * v_W; }
  Vec3 ToWorld(const Vec3& v_I) const { return R_IW_.transpose() * v_I; }
  Quat ToInstruction(const Quat& q_W) const { return Quat(R_IW_ * q_W.toRotationMatrix()); }
  const Eigen::Matrix3d& R_IW() const { return R_IW_; }

 private:
  Eigen::Matrix3d R_IW_;
};

// Directions of instructions, in the instruction frame.
enum class Direction { kLeft, kRight, kUp, kDown, kFront, kBack };
const char* DirectionName(Direction d);
// Parses "left", "right", "up", "down", "front", "back"; nullopt when unknown.
std::optional<Direction> ParseDirection(std::string_view s);
// Axis index (0 = x, 1 = y, 2 = z) and sign (+1/-1) of a direction in the instruction frame.
int DirectionAxis(Direction d);
int DirectionSign(Direction d);

}  // namespace replanbench

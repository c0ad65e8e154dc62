#include "replanbench/common/pose.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"

namespace replanbench {

Pose MakePose(const Vec3& p, const Quat& q) {
  Pose X = Pose::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = p;
  return X;
}

Quat QuatFromWxyz(const double* wxyz) { return Quat(wxyz[0], wxyz[1], wxyz[2], wxyz[3]); }

void QuatToWxyz(const Quat& q, double* wxyz) {
  wxyz[0] = q.w();
  wxyz[1] = q.x();
  wxyz[2] = q.y();
  wxyz[3] = q.z();
}

double AngleBetween(const Quat& a, const Quat& b) {
  const double d = std::abs(a.normalized().dot(b.normalized()));
  return 2.0 * std::acos(std::clamp(d, 0.0, 1.0));
}

InstructionFrame::InstructionFrame() {
  R_IW_ << 0, 1, 0,  //
      0, 0, 1,       //
      1, 0, 0;
}

InstructionFrame InstructionFrame::FromRows(const std::array<Vec3, 3>& rows_in_world) {
  InstructionFrame f;
  for (int i = 0; i < 3; ++i) f.R_IW_.row(i) = rows_in_world[i].transpose();
  RB_CHECK_MSG(std::abs(f.R_IW_.determinant() - 1.0) < 1e-9,
               "instruction frame rows must form a right-handed rotation");
  return f;
}

constexpr auto kDirectionNames = std::to_array<EnumName<Direction>>({{Direction::kLeft, "left"},
                                                                     {Direction::kRight, "right"},
                                                                     {Direction::kUp, "up"},
                                                                     {Direction::kDown, "down"},
                                                                     {Direction::kFront, "front"},
                                                                     {Direction::kBack, "back"}});
static_assert(CoversEnum(kDirectionNames));

const char* DirectionName(Direction d) { return NameOf(kDirectionNames, d); }

std::optional<Direction> ParseDirection(std::string_view s) {
  return ParseName(kDirectionNames, s);
}

int DirectionAxis(Direction d) {
  switch (d) {
    case Direction::kLeft:
    case Direction::kRight:
      return 0;
    case Direction::kUp:
    case Direction::kDown:
      return 1;
    case Direction::kFront:
    case Direction::kBack:
      return 2;
  }
  return 0;
}

int DirectionSign(Direction d) {
  return (d == Direction::kLeft || d == Direction::kUp || d == Direction::kBack) ? 1 : -1;
}

}  // namespace replanbench

#include "replanbench/sim/frames.h"

namespace replanbench::sim {

Pose SitePose(const mjData* d, int site) {
  Pose X = Pose::Identity();
  X.translation() = Vec3(d->site_xpos + 3 * site);
  Eigen::Matrix3d R;
  // site_xmat is row-major
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = d->site_xmat[9 * site + 3 * r + c];
  }
  X.linear() = R;
  return X;
}

}  // namespace replanbench::sim

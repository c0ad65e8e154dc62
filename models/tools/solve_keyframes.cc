// Offline helper: damped-least-squares IK on a TCP site, used once to choose the arm angles of
// the `fixation` and `tools` keyframes that models/make_cell.py writes. Not part of the build:
//
//   g++ -O2 models/tools/solve_keyframes.cc -o /tmp/solve_keyframes -lmujoco
//   /tmp/solve_keyframes models/cell.xml ARM x y z  xGx xGy xGz  zGx zGy zGz
//
// prints the six joint angles (rad) that put ARM_tcp at p with gripper x axis xG (closing) and
// z axis zG (approach), starting from the home keyframe, then from deterministic restarts.
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 12) {
    std::fprintf(stderr, "usage: %s cell.xml ARM x y z xGx xGy xGz zGx zGy zGz\n", argv[0]);
    return 2;
  }
  char err[1000] = "";
  mjModel* m = mj_loadXML(argv[1], nullptr, err, sizeof(err));
  if (!m) {
    std::fprintf(stderr, "%s\n", err);
    return 1;
  }
  mjData* d = mj_makeData(m);
  mj_resetDataKeyframe(m, d, mj_name2id(m, mjOBJ_KEY, "home"));
  const std::string arm = argv[2];
  double p[3], x[3], z[3], y[3];
  for (int i = 0; i < 3; ++i) {
    p[i] = std::atof(argv[3 + i]);
    x[i] = std::atof(argv[6 + i]);
    z[i] = std::atof(argv[9 + i]);
  }
  mju_cross(y, z, x);
  double R[9] = {x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]};
  double qt[4];
  mju_mat2Quat(qt, R);
  const int site = mj_name2id(m, mjOBJ_SITE, (arm + "_tcp").c_str());
  int dof[6], qadr[6], jid[6];
  for (int i = 0; i < 6; ++i) {
    jid[i] = mj_name2id(m, mjOBJ_JOINT, (arm + "_JOINT" + std::to_string(i)).c_str());
    dof[i] = m->jnt_dofadr[jid[i]];
    qadr[i] = m->jnt_qposadr[jid[i]];
  }
  std::vector<double> jacp(3 * m->nv), jacr(3 * m->nv);
  double e[6] = {0};
  double best = 1e9, best_q[6] = {0};
  unsigned seed = 12345;
  for (int attempt = 0; attempt < 60; ++attempt) {
    if (attempt > 0) {
      // deterministic restarts spread over the joint ranges
      for (int i = 0; i < 6; ++i) {
        seed = seed * 1103515245u + 12345u;
        const double u = ((seed >> 8) & 0xffff) / 65535.0;
        const double lo = m->jnt_range[2 * jid[i]], hi = m->jnt_range[2 * jid[i] + 1];
        d->qpos[qadr[i]] = lo + 0.1 * (hi - lo) + 0.8 * u * (hi - lo);
      }
    }
    for (int it = 0; it < 2000; ++it) {
      mj_kinematics(m, d);
      mj_comPos(m, d);
      double qs[4];
      mju_mat2Quat(qs, d->site_xmat + 9 * site);
      for (int i = 0; i < 3; ++i) e[i] = p[i] - d->site_xpos[3 * site + i];
      double dq[3];
      mju_subQuat(dq, qt, qs);  // rotation from current to target, in world? (body frame)
      // mju_subQuat gives the velocity in the frame of qs; rotate into world
      double dqw[3];
      mju_rotVecMat(dqw, dq, d->site_xmat + 9 * site);
      for (int i = 0; i < 3; ++i) e[3 + i] = dqw[i];
      double n = 0;
      for (double v : e) n += v * v;
      if (std::sqrt(n) < 1e-12) break;
      mj_jacSite(m, d, jacp.data(), jacr.data(), site);
      // J (6x6) restricted to the arm dofs
      double J[36], JJt[36], sol[6];
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 6; ++c) {
          J[r * 6 + c] = jacp[r * m->nv + dof[c]];
          J[(r + 3) * 6 + c] = jacr[r * m->nv + dof[c]];
        }
      }
      mju_mulMatMatT(JJt, J, J, 6, 6, 6);
      for (int i = 0; i < 6; ++i) JJt[i * 6 + i] += 1e-6;
      double L[36];
      mju_copy(L, JJt, 36);
      mju_cholFactor(L, 6, 0);
      mju_cholSolve(sol, L, e, 6);
      double step[6];
      mju_mulMatTVec(step, J, sol, 6, 6);
      for (int i = 0; i < 6; ++i) {
        double q = d->qpos[qadr[i]] + 0.5 * step[i];
        const double lo = m->jnt_range[2 * jid[i]], hi = m->jnt_range[2 * jid[i] + 1];
        d->qpos[qadr[i]] = q < lo ? lo : (q > hi ? hi : q);
      }
    }
    double n = 0;
    for (double v : e) n += v * v;
    if (std::sqrt(n) < best) {
      best = std::sqrt(n);
      for (int i = 0; i < 6; ++i) best_q[i] = d->qpos[qadr[i]];
    }
    if (best < 1e-9) break;
  }
  std::printf("residual %.3g\n[", best);
  for (int i = 0; i < 6; ++i) std::printf("%s%.12f", i ? ", " : "", best_q[i]);
  std::printf("]\n");
  return 0;
}

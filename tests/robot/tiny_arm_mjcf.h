// A tiny two-arm MJCF for the motion tests: a torso box, a bench box, a free box on the bench
// and two 6-DoF arms whose kinematic layout follows the NEXTAGE convention (z, y, y, z, y, x).
#pragma once

#include <mujoco/mujoco.h>

#include <cstring>
#include <memory>
#include <string>

namespace replanbench::testing {

inline constexpr const char* kTinyArmsMjcf = R"(
<mujoco model="tiny_arms">
  <compiler angle="radian"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <default>
    <joint damping="0.2" limited="true"/>
    <geom contype="1" conaffinity="1" friction="0.8 0.01 0.001"/>
    <position kp="100" ctrllimited="false"/>
  </default>
  <worldbody>
    <geom name="bench" type="box" pos="0.45 0 -0.22" size="0.3 0.6 0.02"/>
    <body name="CHEST">
      <geom name="torso" type="box" pos="-0.05 0 0.39" size="0.13 0.09 0.15"/>
      <body name="LARM_JOINT0_Link" pos="0 0.145 0.37" quat="0.99144 -0.13053 0 0">
        <joint name="LARM_JOINT0" axis="0 0 1" range="-1.53 1.53"/>
        <geom type="capsule" fromto="0 0 -0.02 0 0 0.02" size="0.04"/>
        <body name="LARM_JOINT1_Link">
          <joint name="LARM_JOINT1" axis="0 1 0" range="-2.44 1.04"/>
          <geom type="capsule" fromto="0 0.095 0 0 0.095 -0.2" size="0.035"/>
          <body name="LARM_JOINT2_Link" pos="0 0.095 -0.25">
            <joint name="LARM_JOINT2" axis="0 1 0" range="-2.75 0"/>
            <geom type="sphere" size="0.03"/>
            <body name="LARM_JOINT3_Link" pos="-0.03 0 0">
              <joint name="LARM_JOINT3" axis="0 0 1" range="-1.83 2.87"/>
              <geom type="capsule" fromto="0 0 -0.05 0 0 -0.2" size="0.03"/>
              <body name="LARM_JOINT4_Link" pos="0 0 -0.235">
                <joint name="LARM_JOINT4" axis="0 1 0" range="-1.74 1.74"/>
                <geom type="capsule" fromto="0 0 0 0 0 -0.06" size="0.03"/>
                <body name="LARM_JOINT5_Link" pos="-0.047 0 -0.09">
                  <joint name="LARM_JOINT5" axis="1 0 0" range="-2.84 2.84"/>
                  <geom type="cylinder" fromto="0 0 0 -0.03 0 0" size="0.022"/>
                  <site name="LARM_flange"/>
                  <body name="LARM_gripper_base" quat="0.70711 0 -0.70711 0">
                    <geom type="box" pos="0 0 0.05" size="0.03 0.04 0.04"/>
                    <site name="LARM_tcp" pos="0 0 0.15"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="RARM_JOINT0_Link" pos="0 -0.145 0.37" quat="0.99144 0.13053 0 0">
        <joint name="RARM_JOINT0" axis="0 0 1" range="-1.53 1.53"/>
        <geom type="capsule" fromto="0 0 -0.02 0 0 0.02" size="0.04"/>
        <body name="RARM_JOINT1_Link">
          <joint name="RARM_JOINT1" axis="0 1 0" range="-2.44 1.04"/>
          <geom type="capsule" fromto="0 -0.095 0 0 -0.095 -0.2" size="0.035"/>
          <body name="RARM_JOINT2_Link" pos="0 -0.095 -0.25">
            <joint name="RARM_JOINT2" axis="0 1 0" range="-2.75 0"/>
            <geom type="sphere" size="0.03"/>
            <body name="RARM_JOINT3_Link" pos="-0.03 0 0">
              <joint name="RARM_JOINT3" axis="0 0 1" range="-2.87 1.83"/>
              <geom type="capsule" fromto="0 0 -0.05 0 0 -0.2" size="0.03"/>
              <body name="RARM_JOINT4_Link" pos="0 0 -0.235">
                <joint name="RARM_JOINT4" axis="0 1 0" range="-1.74 1.74"/>
                <geom type="capsule" fromto="0 0 0 0 0 -0.06" size="0.03"/>
                <body name="RARM_JOINT5_Link" pos="-0.047 0 -0.09">
                  <joint name="RARM_JOINT5" axis="1 0 0" range="-2.84 2.84"/>
                  <geom type="cylinder" fromto="0 0 0 -0.03 0 0" size="0.022"/>
                  <site name="RARM_flange"/>
                  <body name="RARM_gripper_base" quat="0.70711 0 -0.70711 0">
                    <geom type="box" pos="0 0 0.05" size="0.03 0.04 0.04"/>
                    <site name="RARM_tcp" pos="0 0 0.15"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="block" pos="0.45 0.0 -0.15">
      <freejoint/>
      <geom name="block" type="box" size="0.02 0.15 0.02" mass="0.5"/>
    </body>
    <body name="can" pos="0.35 -0.3 -0.15">
      <freejoint/>
      <geom name="can" type="cylinder" size="0.03 0.05" mass="0.2"/>
    </body>
    <body name="ball" pos="0.55 -0.3 -0.17">
      <freejoint/>
      <geom name="ball" type="sphere" size="0.03" mass="0.1"/>
    </body>
  </worldbody>
  <actuator>
    <position name="LARM_JOINT0" joint="LARM_JOINT0"/>
    <position name="LARM_JOINT1" joint="LARM_JOINT1"/>
    <position name="LARM_JOINT2" joint="LARM_JOINT2"/>
    <position name="LARM_JOINT3" joint="LARM_JOINT3"/>
    <position name="LARM_JOINT4" joint="LARM_JOINT4"/>
    <position name="LARM_JOINT5" joint="LARM_JOINT5"/>
  </actuator>
</mujoco>
)";

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;

// Compiles MJCF text through a heap-allocated VFS (mjVFS is megabytes); null on error, with the
// message in *error.
inline MjModelPtr LoadMjcfString(const std::string& xml, std::string* error) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  mj_makeEmptyFileVFS(vfs.get(), "inline.xml", static_cast<int>(xml.size()));
  const int i = mj_findFileVFS(vfs.get(), "inline.xml");
  std::memcpy(vfs->filedata[i], xml.data(), xml.size());
  char buf[1000] = "";
  mjModel* m = mj_loadXML("inline.xml", vfs.get(), buf, sizeof(buf));
  mj_deleteVFS(vfs.get());
  if (error) *error = buf;
  return MjModelPtr(m);
}

}  // namespace replanbench::testing

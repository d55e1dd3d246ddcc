// simulators/virtual_puppet.h: the reference puppet, in software.
//
// The virtual puppet is the device side of the puppet HID profile: given a
// PuppetSpec and a script of joint angles over time, it produces exactly
// the report descriptor, directory reports and pose reports a real puppet
// would send, as a hid-recorder recording. Replaying that recording through
// HidReplayDevice must give back the scripted angles (to the profile's
// resolution: 1.5e-9 rad with 32-bit DOFs).
//
// Pure functions; no I/O and no clock.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/result.h"
#include "protocols/hid/hid_recording.h"
#include "protocols/puppet/puppet_profile.h"

namespace pb {

struct PuppetScriptKey {
  double t_s = 0.0;
  // Joint name -> angle per DOF, radians, in the joint's DOF order. Joints
  // left out are at 0.
  std::map<std::string, std::vector<double>> angles_rad;
};

struct PuppetScript {
  double rate_hz = 50.0;     // frames per second the puppet sends
  double duration_s = 0.0;   // frames at k / rate_hz for k/rate_hz <= duration
  std::vector<PuppetScriptKey> keys;  // sorted by time; angles linear between
  // Times at which the capture button goes down; it is held for 3 frames.
  std::vector<double> capture_presses_s;
};

// The DOF angles of `spec` (in descriptor order: joints, then their DOFs)
// at `t_s`, interpolated linearly between script keys and clamped to each
// DOF's range. Fails when a key names an unknown joint or gives the wrong
// number of DOFs.
Result<std::vector<double>> EvaluatePuppetScript(const PuppetSpec& spec,
                                                 const PuppetScript& script,
                                                 double t_s);

// Buttons held at `t_s` (puppet::kButton* bits).
uint32_t ScriptButtonsAt(const PuppetScript& script, double t_s);

// Records the puppet playing `script`: the directory at t = 0, then one
// frame every 1/rate_hz seconds.
Result<HidRecording> RecordVirtualPuppet(const PuppetSpec& spec,
                                         const PuppetScript& script);

// The bundled session (examples/virtual-puppet-wave.hid is this recording):
// the default puppet waves its left arm, turns its head and twists its
// waist over 4 s, with the capture button pressed at 1.0, 1.8, 2.6 and 3.4 s.
PuppetScript WaveScript();

}  // namespace pb
